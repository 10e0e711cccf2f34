#!/usr/bin/env bash
# Certificates and zenoh configurations for a cambrain cluster with mutual
# TLS and a deny-by-default access-control list.
#
#   deploy/secure/make-certs.sh OUT [--host NAME]... [--port N] [--router]
#                               [--transport quic|tls]
#                               [--worker ID]... [--observer ID]...
#
# Writes into OUT (created; nothing in it is committed):
#   ca.pem, ca-key.pem                  the cluster's own certificate authority
#   coordinator.pem, coordinator-key.pem  CN=coordinator; valid for localhost,
#                                       127.0.0.1 and every --host
#   worker-ID.pem, worker-ID-key.pem    CN=ID, one per --worker
#   observer-ID.pem, observer-ID-key.pem  CN=ID, one per --observer
#   coordinator.json5                   router on quic/0.0.0.0:PORT, mTLS, the ACL
#   worker-ID.json5, observer-ID.json5  clients of quic/HOST:PORT (HOST: the
#                                       first --host, else localhost)
# --transport: quic (the default; UDP) or tls (TLS over TCP, for networks
# that pass only TCP). Both are mutual TLS 1.3 with the same certificates.
# Zenoh 1.10's TLS-over-TCP link drops under traffic both ways (zenoh issue
# #2557: one rustls stream read and written from two threads at once); the
# QUIC link does not, so it is the default. See README.md.
# With --router, a standalone zenohd in the middle holds the listener and
# the ACL instead of the coordinator:
#   router.pem, router-key.pem          CN=router; valid for the same names
#   router.json5                        zenohd on quic/0.0.0.0:PORT, mTLS, the
#                                       ACL, a memory store of the artifacts
#   coordinator.json5                   a client of zenohd as CN=coordinator,
#                                       listening nowhere
#
# The certificate's common name is the identity the ACL checks: a worker may
# hold its own liveliness token, receive its own batches, fetch tasks and
# publish its own ready and fitness messages; an observer may read status,
# progress and artifacts; nothing else gets through. Run it again to add
# workers (the CA is kept if OUT already has one; the coordinator's
# configuration is rewritten with every worker whose certificate is in OUT).
set -euo pipefail

usage() { sed -n '2,36p' "$0" | sed 's/^# \{0,1\}//'; exit "${1:-0}"; }
[ $# -ge 1 ] || usage 1
case "$1" in -h|--help) usage 0 ;; esac
out=$1; shift
hosts=(); workers=(); observers=(); port=7447; router=0; proto=quic
while [ $# -gt 0 ]; do
    case "$1" in
        --host) hosts+=("$2"); shift 2 ;;
        --port) port=$2; shift 2 ;;
        --router) router=1; shift ;;
        --transport)
            case "${2:-}" in quic|tls) proto=$2 ;; *) echo "make-certs.sh: --transport quic or tls, not '${2:-}'" >&2; exit 1 ;; esac
            shift 2 ;;
        --worker) workers+=("$2"); shift 2 ;;
        --observer) observers+=("$2"); shift 2 ;;
        -h|--help) usage 0 ;;
        *) echo "make-certs.sh: unknown argument $1 (see --help)" >&2; exit 1 ;;
    esac
done
id_ok() { [[ "$1" =~ ^[A-Za-z0-9_.-]+$ ]] || { echo "make-certs.sh: $2 id '$1': use letters, digits, '-', '_' or '.'" >&2; exit 1; }; }
for w in "${workers[@]+"${workers[@]}"}"; do id_ok "$w" worker; done
for o in "${observers[@]+"${observers[@]}"}"; do id_ok "$o" observer; done

mkdir -p "$out"
out=$(cd "$out" && pwd)
umask 077
days=825

if [ ! -f "$out/ca.pem" ]; then
    openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
        -keyout "$out/ca-key.pem" -out "$out/ca.pem" -days "$days" \
        -subj "/CN=cambrain cluster CA" \
        -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
fi

# cert NAME CN SAN EKU
cert() {
    local name=$1 cn=$2 san=$3 eku=$4
    openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes \
        -keyout "$out/$name-key.pem" -out "$out/$name.csr" -subj "/CN=$cn" 2>/dev/null
    printf 'basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=%s\nsubjectAltName=%s\n' \
        "$eku" "$san" > "$out/$name.ext"
    openssl x509 -req -in "$out/$name.csr" -CA "$out/ca.pem" -CAkey "$out/ca-key.pem" -CAcreateserial \
        -out "$out/$name.pem" -days "$days" -extfile "$out/$name.ext" 2>/dev/null
    rm -f "$out/$name.csr" "$out/$name.ext"
}

san="DNS:localhost,IP:127.0.0.1"
for h in "${hosts[@]+"${hosts[@]}"}"; do
    if [[ "$h" =~ ^[0-9.]+$ || "$h" == *:* ]]; then san="$san,IP:$h"; else san="$san,DNS:$h"; fi
done
cert coordinator coordinator "$san" "serverAuth,clientAuth"
if [ "$router" = 1 ]; then cert router router "$san" "serverAuth,clientAuth"; fi
for w in "${workers[@]+"${workers[@]}"}"; do cert "worker-$w" "$w" "DNS:$w" clientAuth; done
for o in "${observers[@]+"${observers[@]}"}"; do cert "observer-$o" "$o" "DNS:$o" clientAuth; done
connect_host=${hosts[0]:-localhost}

# Every worker and observer with a certificate in OUT.
all_workers=(); all_observers=()
for f in "$out"/worker-*-key.pem; do [ -e "$f" ] || continue; b=${f##*/worker-}; all_workers+=("${b%-key.pem}"); done
for f in "$out"/observer-*-key.pem; do [ -e "$f" ] || continue; b=${f##*/observer-}; all_observers+=("${b%-key.pem}"); done

q() { printf '"%s"' "$1"; }

# tls_link ROLE CERT: the TLS section of a listener (ROLE listen) or a
# connector (ROLE connect) that shows certificate CERT.
tls_link() {
    cat <<JSON
  transport: {
    link: {
      tls: {
        root_ca_certificate: $(q "$out/ca.pem"),
        ${1}_certificate: $(q "$out/$2.pem"),
        ${1}_private_key: $(q "$out/$2-key.pem"),
        enable_mtls: true,
      },
    },
  },
JSON
}

# The access-control list of whoever holds the listener: deny by default.
acl() {
    cat <<JSON
  access_control: {
    enabled: true,
    default_permission: "deny",
    rules: [
      // Finding a run: the coordinator's liveliness token.
      { id: "discover", permission: "allow", flows: ["ingress"],
        messages: ["liveliness_query", "declare_liveliness_subscriber"], key_exprs: ["cambrain/*/coordinator"] },
      { id: "discover-answers", permission: "allow", flows: ["egress"],
        messages: ["reply", "liveliness_token"], key_exprs: ["cambrain/*/coordinator"] },
      // Any worker may fetch a task by its hash.
      { id: "tasks", permission: "allow", flows: ["ingress"], messages: ["query"], key_exprs: ["cambrain/*/task/*"] },
      { id: "task-answers", permission: "allow", flows: ["egress"], messages: ["reply"], key_exprs: ["cambrain/*/task/*"] },
      // Observers: status and artifacts by query, progress and artifacts by subscription.
      { id: "look", permission: "allow", flows: ["ingress"], messages: ["query", "declare_subscriber"],
        key_exprs: ["cambrain/*/status", "cambrain/*/artifact/*", "cambrain/*/progress"] },
      { id: "look-answers", permission: "allow", flows: ["egress"], messages: ["reply", "put"],
        key_exprs: ["cambrain/*/status", "cambrain/*/artifact/*", "cambrain/*/progress"] },
JSON
    for w in "${all_workers[@]+"${all_workers[@]}"}"; do
        cat <<JSON
      // Worker $w: its own token, batches, ready and fitness keys.
      { id: $(q "w-$w-out"), permission: "allow", flows: ["ingress"], messages: ["put"],
        key_exprs: [$(q "cambrain/*/ready/$w"), $(q "cambrain/*/fitness/$w")] },
      { id: $(q "w-$w-token"), permission: "allow", flows: ["ingress"], messages: ["liveliness_token"],
        key_exprs: [$(q "cambrain/workers/$w")] },
      { id: $(q "w-$w-sub"), permission: "allow", flows: ["ingress"], messages: ["declare_subscriber"],
        key_exprs: [$(q "cambrain/*/batch/$w")] },
      { id: $(q "w-$w-in"), permission: "allow", flows: ["egress"], messages: ["put"],
        key_exprs: [$(q "cambrain/*/batch/$w")] },
JSON
    done
    if [ "$router" = 1 ]; then
        cat <<JSON
      // The coordinator (behind this router): everything on the run's keys.
      { id: "coordinator-all", permission: "allow", flows: ["ingress", "egress"],
        messages: ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                   "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"],
        key_exprs: ["cambrain/**"] },
JSON
    fi
    echo "    ],"
    echo "    subjects: ["
    if [ "$router" = 1 ]; then echo '      { id: "coordinator", cert_common_names: ["coordinator"] },'; fi
    for w in "${all_workers[@]+"${all_workers[@]}"}"; do
        echo "      { id: $(q "worker-$w"), cert_common_names: [$(q "$w")] },"
    done
    for o in "${all_observers[@]+"${all_observers[@]}"}"; do
        echo "      { id: $(q "observer-$o"), cert_common_names: [$(q "$o")] },"
    done
    echo "    ],"
    echo "    policies: ["
    if [ "$router" = 1 ]; then echo '      { id: "p-coordinator", subjects: ["coordinator"], rules: ["coordinator-all"] },'; fi
    for w in "${all_workers[@]+"${all_workers[@]}"}"; do
        echo "      { id: $(q "p-worker-$w"), subjects: [$(q "worker-$w")], rules: [\"discover\", \"discover-answers\", \"tasks\", \"task-answers\", $(q "w-$w-out"), $(q "w-$w-token"), $(q "w-$w-sub"), $(q "w-$w-in")] },"
    done
    for o in "${all_observers[@]+"${all_observers[@]}"}"; do
        echo "      { id: $(q "p-observer-$o"), subjects: [$(q "observer-$o")], rules: [\"discover\", \"discover-answers\", \"look\", \"look-answers\"] },"
    done
    echo "    ],"
    echo "  },"
}

if [ "$router" = 1 ]; then
    {
        cat <<JSON
// Written by deploy/secure/make-certs.sh --router: zenohd 1.10.2 as the
// cluster's router, with mutual TLS ($proto) and a deny-by-default access-control
// list. Rerun the script to add workers; start with:
//   zenohd -c THIS_FILE          (deploy/router/install.sh installs zenohd)
// No REST plugin: HTTP would bypass the certificates and the ACL.
{
  mode: "router",
  listen: { endpoints: ["$proto/0.0.0.0:$port"] },
  scouting: { multicast: { enabled: false } },
  timestamping: { enabled: { router: true, peer: false, client: false } },
JSON
        tls_link listen router
        acl
        cat <<JSON
  plugins_loading: { enabled: true },
  plugins: {
    storage_manager: {
      storages: {
        // Every finished module, kept in memory after the coordinator exits.
        cambrain_artifacts: { key_expr: "cambrain/*/artifact/*", volume: "memory" },
      },
    },
  },
}
JSON
    } > "$out/router.json5"
    {
        cat <<JSON
// Written by deploy/secure/make-certs.sh --router: the coordinator behind
// zenohd (router.json5), a client of it over mutual TLS as CN=coordinator.
// It listens nowhere: everyone else connects to zenohd. (A client, not a
// router: as a router linked to zenohd, a link that dropped and came back
// at once sometimes left it connected but deaf for good.) Start with:
//   cambrain coordinator --config THIS_FILE
{
  mode: "client",
  connect: { endpoints: ["$proto/$connect_host:$port"] },
  scouting: { multicast: { enabled: false } },
JSON
        tls_link connect coordinator
        echo "}"
    } > "$out/coordinator.json5"
else
    {
        cat <<JSON
// Written by deploy/secure/make-certs.sh: the coordinator as a zenoh router
// with mutual TLS ($proto) and a deny-by-default access-control list. Rerun the
// script to add workers; start with: cambrain coordinator --config THIS_FILE
{
  mode: "router",
  listen: { endpoints: ["$proto/0.0.0.0:$port"] },
  scouting: { multicast: { enabled: false } },
JSON
        tls_link listen coordinator
        acl
        echo "}"
    } > "$out/coordinator.json5"
fi

client() {
    local name=$1
    cat > "$out/$name.json5" <<JSON
// Written by deploy/secure/make-certs.sh: a client of the coordinator over
// mutual TLS ($proto), as $name.
{
  mode: "client",
  connect: { endpoints: ["$proto/$connect_host:$port"] },
  scouting: { multicast: { enabled: false } },
  transport: {
    link: {
      tls: {
        root_ca_certificate: $(q "$out/ca.pem"),
        connect_certificate: $(q "$out/$name.pem"),
        connect_private_key: $(q "$out/$name-key.pem"),
        enable_mtls: true,
      },
    },
  },
}
JSON
}
for w in "${workers[@]+"${workers[@]}"}"; do client "worker-$w"; done
for o in "${observers[@]+"${observers[@]}"}"; do client "observer-$o"; done
echo "wrote $out: ca.pem, coordinator.{pem,json5}$([ "$router" = 1 ] && echo ", router.{pem,json5}")${workers[*]+, workers: ${workers[*]}}${observers[*]+, observers: ${observers[*]}}"
