<?xml version="1.0" encoding="UTF-8" ?>
<!-- CEMRRL multi-host Cyclone DDS 0.10.2 template: unicast only, named peers.
     Cyclone expands ${VAR} from the environment, so one file serves every host:
       CEMRRL_DDS_IFACE_ADDR  address of this host's interface on the cluster network
       CEMRRL_DDS_PEER_1..3   addresses (or host names) of the other hosts (unset: this host)
     Add or remove <Peer> lines to match the cluster. Select it with
       CEMRRL_DDS_CONFIG=deploy/cyclonedds/multihost-template.xml (ParticipantOptions.config)
     or, for ddsperf, CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/multihost-template.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="${CEMRRL_DDS_IFACE_ADDR}" multicast="false" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Ethernet MTU is 1500: keep datagrams moderate so IP fragments stay few. -->
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>8000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="${CEMRRL_DDS_IFACE_ADDR}" />
        <Peer Address="${CEMRRL_DDS_PEER_1:-${CEMRRL_DDS_IFACE_ADDR}}" />
        <Peer Address="${CEMRRL_DDS_PEER_2:-${CEMRRL_DDS_IFACE_ADDR}}" />
        <Peer Address="${CEMRRL_DDS_PEER_3:-${CEMRRL_DDS_IFACE_ADDR}}" />
      </Peers>
    </Discovery>
    <Internal>
      <Watermarks>
        <WhcHigh>8MB</WhcHigh>
      </Watermarks>
    </Internal>
  </Domain>
</CycloneDDS>
