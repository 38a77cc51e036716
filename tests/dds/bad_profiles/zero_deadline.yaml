# expect: 4: must be > 0
profiles:
  s:
    deadline: 0ms
