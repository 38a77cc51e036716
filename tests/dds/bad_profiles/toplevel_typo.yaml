# expect: 2: unknown top-level key 'profile'
profile:
  s: {}
