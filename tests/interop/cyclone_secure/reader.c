/* A Cyclone DDS participant (Debian's 0.10, with its DDS Security plugins) that reads a secure
 * swarm's genome offers (rt/genome_offers): tests/security.rs,
 * `cyclone_dds_with_the_swarms_credentials_reads_a_secure_swarm`.
 *
 * usage: reader DOMAIN SECONDS [ENCLAVE_DIR]
 * With ENCLAVE_DIR (an enclave of an evoswarm keystore) the participant authenticates with its
 * files; without it, it takes part unauthenticated. Prints "offers N robots R" (N offers read
 * from R distinct robots) and exits 0. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "dds/dds.h"
#include "offer.h"

#define PLUGINS "/usr/lib/x86_64-linux-gnu/libddsc0debian/"

static void prop(dds_qos_t *q, const char *name, const char *dir, const char *file) {
  char v[4096];
  if (file)
    snprintf(v, sizeof v, "file:%s/%s", dir, file);
  else
    snprintf(v, sizeof v, "%s", dir);
  dds_qset_prop(q, name, v);
}

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: %s DOMAIN SECONDS [ENCLAVE_DIR]\n", argv[0]);
    return 2;
  }
  dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  double seconds = atof(argv[2]);
  dds_qos_t *pq = dds_create_qos();
  if (argc > 3) {
    const char *d = argv[3];
    prop(pq, "dds.sec.auth.library.path", PLUGINS "libdds_security_auth.so", NULL);
    prop(pq, "dds.sec.auth.library.init", "init_authentication", NULL);
    prop(pq, "dds.sec.auth.library.finalize", "finalize_authentication", NULL);
    prop(pq, "dds.sec.crypto.library.path", PLUGINS "libdds_security_crypto.so", NULL);
    prop(pq, "dds.sec.crypto.library.init", "init_crypto", NULL);
    prop(pq, "dds.sec.crypto.library.finalize", "finalize_crypto", NULL);
    prop(pq, "dds.sec.access.library.path", PLUGINS "libdds_security_ac.so", NULL);
    prop(pq, "dds.sec.access.library.init", "init_access_control", NULL);
    prop(pq, "dds.sec.access.library.finalize", "finalize_access_control", NULL);
    prop(pq, "dds.sec.auth.identity_ca", d, "identity_ca.cert.pem");
    prop(pq, "dds.sec.auth.identity_certificate", d, "cert.pem");
    prop(pq, "dds.sec.auth.private_key", d, "key.pem");
    prop(pq, "dds.sec.access.permissions_ca", d, "permissions_ca.cert.pem");
    prop(pq, "dds.sec.access.governance", d, "governance.p7s");
    prop(pq, "dds.sec.access.permissions", d, "permissions.p7s");
  }
  dds_entity_t p = dds_create_participant(domain, pq, NULL);
  dds_delete_qos(pq);
  if (p < 0) {
    fprintf(stderr, "reader: dds_create_participant: %s\n", dds_strretcode(-p));
    return 1;
  }
  dds_entity_t t = dds_create_topic(p, &evoswarm_msgs_msg_dds__GenomeOffer__desc,
                                    "rt/genome_offers", NULL, NULL);
  if (t < 0) {
    fprintf(stderr, "reader: dds_create_topic: %s\n", dds_strretcode(-t));
    return 1;
  }
  /* The offers' QoS (docs/PROTOCOL.md): reliable, transient local, keep last 256. */
  dds_qos_t *rq = dds_create_qos();
  dds_qset_reliability(rq, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(rq, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(rq, DDS_HISTORY_KEEP_LAST, 256);
  dds_entity_t r = dds_create_reader(p, t, rq, NULL);
  dds_delete_qos(rq);
  if (r < 0) {
    fprintf(stderr, "reader: dds_create_reader: %s\n", dds_strretcode(-r));
    return 1;
  }
  long offers = 0;
  int seen[1024] = {0};
  int robots = 0;
  dds_time_t end = dds_time() + (dds_duration_t)(seconds * 1e9);
  while (dds_time() < end) {
    void *samples[16] = {NULL};
    dds_sample_info_t infos[16];
    int n = dds_take(r, samples, infos, 16, 16);
    for (int i = 0; i < n; i++) {
      if (!infos[i].valid_data)
        continue;
      const evoswarm_msgs_msg_dds__GenomeOffer_ *o = samples[i];
      offers++;
      if (o->robot < 1024 && !seen[o->robot]) {
        seen[o->robot] = 1;
        robots++;
      }
    }
    if (n > 0)
      dds_return_loan(r, samples, n);
    else
      dds_sleepfor(DDS_MSECS(20));
  }
  printf("offers %ld robots %d\n", offers, robots);
  dds_delete(p);
  return 0;
}
