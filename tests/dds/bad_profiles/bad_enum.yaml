# expect: 4: must be one of best_effort, reliable
profiles:
  sensor:
    reliability: sometimes
