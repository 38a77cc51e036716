<?xml version="1.0" encoding="UTF-8"?>
<!--
  encircle's Cyclone DDS configuration for real deployments: robots and the base station on one
  (lossy) WiFi network. Cyclone DDS 0.10.2. Tests, CI and the simulation never use this file:
  they use cyclonedds-loopback.xml.

  BEFORE USE, edit the two places marked EDIT:
    1. the interface name (`ip -br link` on each host: wlan0, wlp2s0, ...), and
    2. the peer list: the address of every OTHER host of the deployment (robots and base
       station). The 203.0.113.x addresses below are RFC 5737 documentation placeholders that
       route nowhere; replace them all.
  Every host may use the same file with its own interface name; listing a host's own address
  among the peers is harmless.

  Host settings that go with it (Linux, as root):
    sysctl -w net.core.rmem_max=8388608       # lets SocketReceiveBufferSize below take effect
    sysctl -w net.ipv4.ipfrag_time=3          # only matters if something still IP-fragments
  Select it with ParticipantOptions::cyclone_config, a manifest's dds_config, or
  CYCLONEDDS_URI=file:///path/to/cyclonedds-wifi.xml.

  Why each value is what it is: comments beside it; measurements behind them: docs/qos.md
  ("Lossy-link experiment").
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <!-- EDIT: the WiFi interface of this host. presence_required (default true) makes
             participant creation fail with a clear error if the name is wrong, instead of
             silently falling back to another (e.g. wired) interface. -->
        <NetworkInterface name="wlan0" presence_required="true" />
      </Interfaces>
      <!-- Multicast only for participant discovery (SPDP); endpoint discovery, data,
           heartbeats, acks and retransmits all go unicast. WiFi delivers multicast at the
           lowest basic rate and without link-layer retransmission, so its loss is much
           higher and burstier than unicast (Cyclone PR #222). Cyclone picks the same
           for interfaces it recognises as wireless; stating it makes the choice independent
           of that detection (USB dongles, bridges, VPNs are not always recognised). -->
      <AllowMulticast>spdp</AllowMulticast>
      <!-- Datagrams below the WiFi MTU: 1500 B MTU - 20 (IPv4) - 8 (UDP) = 1472 B of UDP
           payload; 1400 B leaves room for tunnels/VLAN headers. Cyclone's default 14720 B
           datagram is ~10 IP fragments, and losing any one loses the whole datagram (and
           every sample in it), so at 5 % per-frame loss a 14.7 kB datagram is lost 40 % of
           the time, a 1400 B one 5 %. A 40 KB image is now ~32 datagrams: best effort loses
           the whole image if any is lost, reliable retransmits just the missing fragments
           (NACKFRAG). -->
      <MaxMessageSize>1400B</MaxMessageSize>
      <!-- Retransmissions (mostly single fragments) in datagrams of the same bound. -->
      <MaxRexmitMessageSize>1400B</MaxRexmitMessageSize>
      <!-- DDSI fragment payload: 1400 B minus RTPS header (20), INFO_DST (16), INFO_TS (12) and
           DATA_FRAG (~36) submessages, rounded down; one fragment per datagram. -->
      <FragmentSize>1280B</FragmentSize>
    </General>
    <Discovery>
      <!-- Unicast discovery over the peer list needs fixed port numbers per process:
           7400 + 250*domain + 10 + 2*index (+1 for data). auto takes the first free index. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Cyclone sends each SPDP round to every peer at every index 0..Max, so this bounds
           the unicast discovery traffic: (#peers x 10) packets of ~0.4 kB per SPDP interval.
           Ten processes per host is plenty for a container per host plus CLI tools; raise it
           if a host runs more (the 11th process cannot create its participant: no free
           participant index). -->
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <Peers>
        <!-- EDIT: every other host of the deployment (IP address or host name). -->
        <Peer address="203.0.113.10" />  <!-- base station -->
        <Peer address="203.0.113.11" />  <!-- robot r1 -->
        <Peer address="203.0.113.12" />  <!-- robot r2 -->
        <Peer address="203.0.113.13" />  <!-- robot r3 -->
      </Peers>
      <!-- The lease is how long a silent remote participant is kept before everything it owns
           is deleted (its writers unmatch, readers see NOT_ALIVE, reliable state is lost and
           rediscovery costs a full SEDP exchange). On a busy link any data/heartbeat/ack
           renews it; on an idle one only SPDP does. 30 s lease with SPDP every 3 s: ten
           consecutive SPDP messages must be lost (0.2^10 = 1e-7 at 20 % loss), or the link
           must be down for ~27 s (a WiFi roam or a robot behind an obstacle takes a few
           seconds), before a peer is dropped. Liveness of the DATA is not the lease's job:
           the state and command profiles' 500 ms deadlines report a silent pose or command
           stream and stop the robot. The price: a crashed host's endpoints linger up to 30 s
           in discovery (harmless: nothing is delivered from them). Cyclone's default is a
           10 s lease with SPDP every 8 s, which two lost SPDPs in a row can expire. -->
      <LeaseDuration>30s</LeaseDuration>
      <SPDPInterval>3s</SPDPInterval>
    </Discovery>
    <Internal>
      <!-- Room for bursts: a 40 KB image is ~32 datagrams arriving back to back, three robots'
           cameras and their retransmits together several hundred kB. The default (~1 MB
           requested, whatever the kernel allows, often 208 kB) drops datagrams under bursts,
           which is loss on top of the radio's. 8 MB needs net.core.rmem_max raised (above);
           "default" as the minimum means: never fail, take what the kernel grants. -->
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
