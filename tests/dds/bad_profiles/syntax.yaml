# expect: 4: YAML syntax
profiles:
  s: {reliability: reliable
