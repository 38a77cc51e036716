# expect: 4: a duration needs a unit
profiles:
  s:
    deadline: 100
