# expect: 7: QoS override 'out: telepathy': unknown profile
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        qos: {out: telepathy}
