<?xml version="1.0" encoding="UTF-8" ?>
<!-- CEMRRL loopback Cyclone DDS 0.10.2 configuration with DDS Security on: loopback.xml
     plus the <Security> section of multihost-template.xml. For ddsperf and other plain
     Cyclone tools on a secured run (docs/benchmarks.md, DDS Security); cemrrl processes get
     the same from loopback.xml and `--security DIR`. -->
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
