#pragma once
/// @file
/// The registry of component types. A component class C declares
///   using Options = ...;                                  // its options struct
///   static void declare(ComponentDecl<Options>& d);       // doc, parameters, ports
///   explicit C(Context& ctx);
/// and registers with one line in its .cpp:  ENCIRCLE_REGISTER_COMPONENT(type_name, C)
#include <any>
#include <concepts>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/runtime/component.hpp"
#include "encircle/runtime/params.hpp"
#include "encircle/runtime/ports.hpp"

namespace encircle::runtime {

/// Declaration of a component type: documentation, parameters, ports as a function of options.
template <class O>
class ComponentDecl : public ParamDecl<O> {
 public:
  void doc(std::string d) { doc_ = std::move(d); }
  void ports(std::function<void(const O&, PortSet&)> f) { ports_ = std::move(f); }
  const std::string& doc_text() const { return doc_; }
  const std::function<void(const O&, PortSet&)>& ports_fn() const { return ports_; }

 private:
  std::string doc_;
  std::function<void(const O&, PortSet&)> ports_;
};

/// Everything the framework knows about a component type, type-erased.
struct ComponentType {
  std::string name;
  std::string doc;
  std::deque<FieldInfo> fields;
  /// The rules the options' validate() checks on the defaults (where describe()'s rules come from).
  std::vector<OptionRule> option_rules;
  std::function<std::any()> make_defaults;
  /// Parses a params map into options (starting from defaults); collects diagnostics.
  std::function<std::any(const ParamNode& params, std::vector<Diagnostic>& errors)> parse;
  std::function<std::vector<PortDecl>(const std::any& options)> ports;
  std::function<std::unique_ptr<Component>(Context&)> create;
  /// Parameter docs with default values.
  std::vector<ParamSpec> describe() const;
};

template <class O>
concept HasValidate = requires(const O& o) { o.validate(); };

class Registry {
 public:
  template <class C>
  void add(const std::string& type_name) {
    using O = typename C::Options;
    auto decl = std::make_shared<ComponentDecl<O>>();
    C::declare(*decl);
    ComponentType t;
    t.name = type_name;
    t.doc = decl->doc_text();
    t.fields = decl->fields();
    {
      const O defaults{};
      for (auto& f : t.fields) f.spec.default_text = f.format(&defaults);
    }
    if constexpr (HasValidate<O>) {
      // The documented rules come from validate() itself (run on the defaults, recording).
      RuleRecording recording;
      try {
        O{}.validate();
      } catch (const std::exception&) {
        // a rule outside the checker refused the defaults (required fields empty): the rules
        // recorded so far still document the options
      }
      t.option_rules = recording.rules();
      attach_rules(t.fields, t.option_rules);
    }
    t.make_defaults = [] { return std::any(O{}); };
    t.parse = [decl, type_name](const ParamNode& params, std::vector<Diagnostic>& errors) -> std::any {
      O o{};
      std::set<std::string> failed;  // keys whose value was refused (the default stayed)
      const std::size_t parse_errors = errors.size();
      parse_fields(type_name, decl->fields(), &o, params, errors, &failed);
      if constexpr (HasValidate<O>) {
        const bool parsed = errors.size() == parse_errors;
        try {
          o.validate();
        } catch (const OptionError& e) {
          report_option_issues(type_name, decl->fields(), params, e.issues(), failed, parsed, errors);
        } catch (const std::exception& e) {
          if (parsed) errors.push_back(params.error(type_name + ": " + e.what()));
        }
      }
      return std::any(std::move(o));
    };
    t.ports = [decl](const std::any& a) {
      PortSet ps;
      if (decl->ports_fn()) decl->ports_fn()(std::any_cast<const O&>(a), ps);
      return ps.ports();
    };
    t.create = [](Context& ctx) -> std::unique_ptr<Component> { return std::make_unique<C>(ctx); };
    types_[type_name] = std::move(t);
  }

  const ComponentType* find(const std::string& name) const {
    auto it = types_.find(name);
    return it == types_.end() ? nullptr : &it->second;
  }
  const std::map<std::string, ComponentType>& types() const { return types_; }

  /// Shared by all types: unknown keys, required fields, per-field parsing. `failed` (optional)
  /// receives the names of parameters that were refused or are missing though required.
  static void parse_fields(const std::string& type_name, const std::deque<FieldInfo>& fields, void* options,
                           const ParamNode& params, std::vector<Diagnostic>& errors,
                           std::set<std::string>* failed = nullptr);
  /// The parameter an option named by validate() ("camera.source.fps", "k[0]") is: the one
  /// whose name (or validated_as name) is the option's last dotted components; nullptr if none.
  static const FieldInfo* field_of_option(const std::deque<FieldInfo>& fields, const std::string& option);
  /// Each issue of validate() as a diagnostic at the manifest line of its key; at the params
  /// node, saying "default", when the key was not given; issues of keys already refused by
  /// parsing are dropped, and issues naming no parameter are kept only when parsing succeeded.
  static void report_option_issues(const std::string& type_name, const std::deque<FieldInfo>& fields,
                                   const ParamNode& params, const std::vector<OptionIssue>& issues,
                                   const std::set<std::string>& failed, bool parsed,
                                   std::vector<Diagnostic>& errors);
  /// Adds each recorded rule to the documented rule of its parameter.
  static void attach_rules(std::deque<FieldInfo>& fields, const std::vector<OptionRule>& rules);

 private:
  std::map<std::string, ComponentType> types_;
};

/// Fills the registry with every component linked into the executable (generated at build time).
void register_all_components(Registry& r);
/// The process-wide registry, filled on first use.
const Registry& component_registry();

}  // namespace encircle::runtime

/// One line per component: makes the component known to the `encircle` executable.
#define ENCIRCLE_REGISTER_COMPONENT(NAME, CLASS)                                \
  void encircle_register_component_##NAME(::encircle::runtime::Registry& r) {   \
    r.add<CLASS>(#NAME);                                                        \
  }
