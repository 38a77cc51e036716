# expect: 6: inheritance cycle
profiles:
  a:
    base: b
  b:
    base: a
