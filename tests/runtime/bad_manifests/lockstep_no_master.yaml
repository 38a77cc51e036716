# expect: 5: clock.master: a lockstep clock needs the host that drives it
system: t
domain: 3
clock:
  mode: lockstep
hosts:
  a:
    components: []
