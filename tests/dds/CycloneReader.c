/* A Cyclone DDS reader of the Punctual prediction topic, built from the same IDL with
 * Cyclone's idlc: the proof that the wire format is plain DDS and not Fast DDS only.
 * Prints "ready" once its reader exists, then one line of key=value pairs per received
 * prediction; exits 0 after <count> predictions, 1 when <timeout_s> passes first.
 * Usage: punctual-dds-cyclone-reader <domain> <partition> <count> <timeout_s>
 * Loopback-only networking comes from CYCLONEDDS_URI, set by the test. */
#include <stdio.h>
#include <stdlib.h>

#include "dds/dds.h"
#include "Punctual.h"

#define TOPIC_NAME "punctual_prediction"

static void print_prediction(const punctual_msg_Prediction *p) {
  printf("prediction robot_id=%s task_id=%s environment=%s mode=%d verdict=%d "
         "history_count=%u min_history=%u deadline_s=%.17g cet_s=%.17g pat_s=%.17g "
         "tat_s=%.17g tafo_s=%.17g tafo_formula_s=%.17g tmo_s=%.17g "
         "auxiliary_correction_s=%.17g criterion=%d auxiliary_class=%d auxiliary_count=%u "
         "reduced=%d remaining_s=%.17g estimated_return_s=%.17g "
         "estimated_return_base_s=%.17g slack_s=%.17g made_at_s=%.17g\n",
         p->robot_id, p->task_id, p->environment, (int)p->mode, (int)p->verdict,
         (unsigned)p->history_count, (unsigned)p->min_history, p->deadline_s, p->cet_s,
         p->pat_s, p->tat_s, p->tafo_s, p->tafo_formula_s, p->tmo_s,
         p->auxiliary_correction_s, (int)p->criterion, (int)p->auxiliary_class,
         (unsigned)p->auxiliary_count, p->reduced ? 1 : 0, p->remaining_s,
         p->estimated_return_s, p->estimated_return_base_s, p->slack_s, p->made_at_s);
  fflush(stdout);
}

int main(int argc, char **argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: %s <domain> <partition> <count> <timeout_s>\n", argv[0]);
    return 2;
  }
  const dds_domainid_t domain = (dds_domainid_t)atoi(argv[1]);
  const char *partition = argv[2];
  const int count = atoi(argv[3]);
  const dds_time_t deadline = dds_time() + DDS_SECS(atoi(argv[4]));

  dds_entity_t participant = dds_create_participant(domain, NULL, NULL);
  if (participant < 0) {
    fprintf(stderr, "dds_create_participant: %s\n", dds_strretcode(-participant));
    return 1;
  }
  dds_entity_t topic =
      dds_create_topic(participant, &punctual_msg_Prediction_desc, TOPIC_NAME, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic: %s\n", dds_strretcode(-topic));
    return 1;
  }
  dds_qos_t *sub_qos = dds_create_qos();
  dds_qset_partition1(sub_qos, partition);
  dds_entity_t subscriber = dds_create_subscriber(participant, sub_qos, NULL);
  dds_delete_qos(sub_qos);

  /* The same contract as punctual_state_reader. */
  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_entity_t reader = dds_create_reader(subscriber, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "dds_create_reader: %s\n", dds_strretcode(-reader));
    return 1;
  }
  dds_set_status_mask(reader, DDS_DATA_AVAILABLE_STATUS);
  dds_entity_t waitset = dds_create_waitset(participant);
  dds_waitset_attach(waitset, reader, reader);
  printf("ready\n");
  fflush(stdout);

  int received = 0;
  int rc = 1;
  while (received < count) {
    const dds_time_t now = dds_time();
    if (now >= deadline) break;
    dds_waitset_wait(waitset, NULL, 0, deadline - now);
    void *samples[1] = {NULL};
    dds_sample_info_t infos[1];
    for (;;) {
      samples[0] = NULL;
      const dds_return_t n = dds_take(reader, samples, infos, 1, 1);
      if (n <= 0) break;
      if (infos[0].valid_data) {
        print_prediction((const punctual_msg_Prediction *)samples[0]);
        ++received;
      }
      dds_return_loan(reader, samples, n);
    }
  }
  if (received >= count) rc = 0;
  dds_delete(participant);
  return rc;
}
