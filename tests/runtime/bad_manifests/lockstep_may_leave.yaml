# expect: 11: clock.may_leave: 'ghost' is not a host of this manifest
# expect: 11: clock.may_leave: 'a' drives the clock; the run ends when it leaves
# expect: 13: clock.leave_at.b must be > 0
# expect: 14: clock.leave_at.c: 'c' must also be in clock.may_leave
# expect: 15: clock.leave_at.b2: expected a string
system: t
domain: 3
clock:
  mode: lockstep
  master: a
  may_leave: [b, ghost, a, b2]
  leave_at:
    b: 0s
    c: 5s
    b2: [1]
hosts:
  a:
    components: []
  b:
    components: []
  b2:
    components: []
  c:
    components: []
