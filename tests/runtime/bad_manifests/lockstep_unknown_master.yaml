# expect: 6: clock.master 'sim' is not a host of this manifest
system: t
domain: 3
clock:
  mode: lockstep
  master: sim
hosts:
  a:
    components: []
