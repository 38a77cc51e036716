# expect: 8: clock.peer_acks must be true or false
system: t
domain: 3
clock:
  mode: lockstep
  master: a
  # a typo for false must not be taken for the default
  peer_acks: flase
hosts:
  a:
    components: []
