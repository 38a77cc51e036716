# expect: 7: YAML syntax
system: t
domain: 3
hosts:
  a:
    components: [ {type: ticker
