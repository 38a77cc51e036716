# expect: 4: expected a scalar value
profiles:
  s:
    reliability: [reliable]
