<?xml version="1.0" encoding="UTF-8" ?>
<!-- CEMRRL multi-host Cyclone DDS 0.10.2 template: unicast only, named peers.
     Cyclone expands ${VAR} from the environment, so one file serves every host:
       CEMRRL_DDS_IFACE_ADDR  address of this host's interface on the cluster network
       CEMRRL_DDS_PEER_1..3   addresses (or host names) of the other hosts (unset: this host)
     Add or remove <Peer> lines to match the cluster. Select it with
       CEMRRL_DDS_CONFIG=deploy/cyclonedds/multihost-template.xml (ParticipantOptions.config)
     or, for ddsperf, CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/multihost-template.xml
     DDS Security is on: a cluster network is not a trusted one (see <Security> below). -->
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
    <!-- DDS Security on (docs/architecture.md, Security): the folder made by
         `cemrrl security init --dir DIR`, named by CEMRRL_SECURITY_DIR (absolute). cemrrl
         processes need `--security DIR` too and then load their own role's identity (they
         refuse to start with this file and no folder); other Cyclone tools such as
         ddsperf use the identity named by CEMRRL_SECURITY_IDENTITY (learner, actor or
         monitor; default actor) and CEMRRL_SECURITY_PROTECTION (sign or encrypt, as every
         process of the run). Debian ships the plugins outside the loader path:
         CEMRRL_DDS_SECURITY_LIBDIR overrides their folder. -->
    <Security>
      <Authentication>
        <Library path="${CEMRRL_DDS_SECURITY_LIBDIR:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_auth.so"
                 initFunction="init_authentication" finalizeFunction="finalize_authentication" />
        <IdentityCertificate>file:${CEMRRL_SECURITY_DIR}/${CEMRRL_SECURITY_IDENTITY:-actor}.pem</IdentityCertificate>
        <IdentityCA>file:${CEMRRL_SECURITY_DIR}/identity_ca.pem</IdentityCA>
        <PrivateKey>file:${CEMRRL_SECURITY_DIR}/${CEMRRL_SECURITY_IDENTITY:-actor}.key</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="${CEMRRL_DDS_SECURITY_LIBDIR:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_ac.so"
                 initFunction="init_access_control" finalizeFunction="finalize_access_control" />
        <PermissionsCA>file:${CEMRRL_SECURITY_DIR}/permissions_ca.pem</PermissionsCA>
        <Governance>file:${CEMRRL_SECURITY_DIR}/governance_${CEMRRL_SECURITY_PROTECTION:-sign}.p7s</Governance>
        <Permissions>file:${CEMRRL_SECURITY_DIR}/permissions_${CEMRRL_SECURITY_IDENTITY:-actor}.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="${CEMRRL_DDS_SECURITY_LIBDIR:-/usr/lib/x86_64-linux-gnu/libddsc0debian}/libdds_security_crypto.so"
                 initFunction="init_crypto" finalizeFunction="finalize_crypto" />
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
