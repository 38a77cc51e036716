# expect: 3: ownership_strength needs ownership: exclusive
profiles:
  s:
    ownership_strength: 3
