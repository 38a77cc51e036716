# expect: 7: remap of unknown port 'output' (ports: out)
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        remap: {output: rt/x}
