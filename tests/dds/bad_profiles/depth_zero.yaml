# expect: 4: must be >= 1
profiles:
  s:
    depth: 0
