# expect: 3: keep_all must be bounded
profiles:
  s:
    history: keep_all
