# expect: 4: unknown key 'sensor.reliabilty'
profiles:
  sensor:
    reliabilty: best_effort
