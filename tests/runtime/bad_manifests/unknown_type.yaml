# expect: 7: unknown component type 'tiker'
system: t
domain: 3
hosts:
  a:
    components:
      - type: tiker
