# expect: 11: QoS incompatible on 'rt/test/ticks': writer a/ticker.out (profile state, line 8) and reader b/relay.in (profile latched): RELIABILITY
# expect: 11: DURABILITY
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
  b:
    components:
      - type: relay
        qos: {in: latched}
