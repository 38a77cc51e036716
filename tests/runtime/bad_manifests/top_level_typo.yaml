# expect: 4: unknown key 'host' in manifest
system: t
domain: 3
host:
  a:
    components: []
