# expect: 5: clock.step = '10': a duration needs a unit
system: t
domain: 3
clock:
  step: 10
hosts:
  a:
    components: []
