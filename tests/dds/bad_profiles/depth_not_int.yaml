# expect: 5: expected an integer
profiles:
  sensor:
    history: keep_last
    depth: two
