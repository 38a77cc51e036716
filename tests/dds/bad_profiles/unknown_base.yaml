# expect: 4: unknown profile 'nope'
profiles:
  s:
    base: nope
