# expect: 4: dds_config
system: t
domain: 3
dds_config: does-not-exist.xml
hosts:
  a:
    components: []
