# expect: 9: unknown parameter 'colour'
# expect: 10: unknown component type 'nope'
# expect: 13: ticker.period_s = 0: must be > 0
system: t
domain: 3
hosts:
  a:
    components:
      - {type: ticker, params: {colour: red}}
      - {type: nope}
  b:
    components:
      - {type: ticker, name: t2, params: {period_s: 0}}
