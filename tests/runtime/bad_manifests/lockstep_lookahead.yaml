# expect: 7: clock.lookahead must be true or false
system: t
domain: 3
clock:
  mode: lockstep
  master: a
  lookahead: yes please
hosts:
  a:
    components: []
