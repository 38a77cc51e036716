# expect: 3: must be a map of policies
profiles:
  s: reliable
