# expect: 9: unknown parameter 'speed'
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        params:
          speed: 3
