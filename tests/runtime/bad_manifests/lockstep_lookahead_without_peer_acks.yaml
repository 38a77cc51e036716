# expect: 8: clock.lookahead: true needs every host to read the others' acks, which clock.peer_acks: false forbids
system: t
domain: 3
clock:
  mode: lockstep
  master: a
  peer_acks: false
  lookahead: true
hosts:
  a:
    components: []
