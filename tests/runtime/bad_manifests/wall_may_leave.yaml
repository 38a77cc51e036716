# expect: 6: clock.may_leave / clock.leave_at: only with mode: lockstep
system: t
domain: 3
clock:
  mode: wall
  may_leave: [b]
hosts:
  a:
    components: []
  b:
    components: []
