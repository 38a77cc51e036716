<?xml version="1.0" encoding="UTF-8"?>
<!--
  encircle's default Cyclone DDS configuration: every test, tool and CI run uses it.
  Loopback only. Nothing leaves 127.0.0.0/8:
  - the only interface is `lo` (Cyclone then disables multicast on it and discovers by unicast
    over participant indices);
  - AllowMulticast false, so no multicast socket is ever joined on any interface;
  - the only discovery peer is 127.0.0.1 (one locator per participant index 0..MaxAutoParticipantIndex).
  MaxAutoParticipantIndex is raised from Cyclone's default 9: a full simulated deployment (a
  process per host plus the CLI tools, several runs of ctest in parallel on different domains)
  needs more than 10 participants per domain. Ports: 7400 + 250·domain + 10 + 2·index (+1).
  Lossy links are emulated by appending
  <Internal><Test><XmitLossiness>N</XmitLossiness></Test></Internal> (per mille, sender side).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- loopback MTU is 64 KiB: whole 40 KB images fit in one datagram, no IP fragmentation -->
      <MaxMessageSize>65000B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
    </Discovery>
    <Internal>
      <!-- 3 cameras × 30 Hz × 40 KB bursts: keep the kernel from dropping datagrams on loopback -->
      <SocketReceiveBufferSize min="default" max="8MB" />
      <!-- No sample above 16 MiB (serialised) is sent or accepted: a writer's dds_write fails,
           a remote writer's sample is dropped with "dropping oversize" in the log, before it is
           reassembled (Cyclone's default is 2 GiB, so a hostile or broken peer could make every
           reader allocate that much). The largest samples here are a 3-camera FrameSet of JPEGs
           (~150 kB at 640x480, ~2.5 MB for four 1080p cameras) and CoSLAM's map (64 B a
           point). tests/dds DdsLimits checks the bound. -->
      <MaxSampleSize>16MiB</MaxSampleSize>
    </Internal>
  </Domain>
</CycloneDDS>
