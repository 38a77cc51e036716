# expect: 9: topic 'rt/test/ticks' has type sensor_msgs::msg::dds_::CompressedImage_ here but encircle::msg::Header
system: t
domain: 3
hosts:
  a:
    components:
      - type: ticker
        name: t1
      - type: image_sink
        params: {topic: rt/test/ticks}
