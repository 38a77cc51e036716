# expect: 8: ticker.count = 12: must be in [0, 10]
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        params: {count: 12}
