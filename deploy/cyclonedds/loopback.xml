<?xml version="1.0" encoding="UTF-8" ?>
<!-- CEMRRL default Cyclone DDS 0.10.2 configuration: everything stays on this host.
     Element names checked against /usr/include/dds/ddsi/ddsi_cfgelems.h (0.10.2).
     Compiled into cemrrl_idl and used by every process and test unless CEMRRL_DDS_CONFIG
     (or ParticipantOptions.config) names another file. For ddsperf: CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/loopback.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <!-- Loopback only, never multicast: nothing leaves the host. -->
      <Interfaces>
        <NetworkInterface address="127.0.0.1" multicast="false" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Large UDP datagrams (loopback MTU is 64 KiB): a 1.5 KB transition is one
           message, a 0.3-3 MB weight blob a few dozen fragments instead of thousands. -->
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <!-- Unicast discovery: probe the participant-index ports on 127.0.0.1. The default
           MaxAutoParticipantIndex 9 admits only 10 processes per host and domain. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1" />
      </Peers>
    </Discovery>
    <Internal>
      <!-- Bigger socket buffers: an unbatched writer sends one datagram per sample and a
           reader process that falls behind for a moment otherwise loses datagrams to a full
           receive buffer (then NACK + retransmit). Requested, not required: a host with a
           smaller net.core.rmem_max / wmem_max gets what it allows. Measured in
           idl/dds/README.md (Benchmarks): unbatched cross-process ~1.5x. -->
      <SocketReceiveBufferSize max="4MiB" />
      <SocketSendBufferSize max="1MiB" />
      <Watermarks>
        <!-- >= 2x the largest weight blob (~3 MB) so a weight push never stalls on it. -->
        <WhcHigh>8MB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
