# expect: 8: component name 'ticker' is already used (line 7)
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
      - type: ticker
