# expect: 8: params: expected a map
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        params: [1, 2]
