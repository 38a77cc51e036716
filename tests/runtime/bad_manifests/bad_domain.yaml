# expect: 3: domain must be an integer in [0, 230]
system: t
domain: 999
hosts:
  a:
    components: []
