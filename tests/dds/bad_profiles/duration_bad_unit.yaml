# expect: 4: unknown duration unit
profiles:
  s:
    lifespan: 3 fortnights
