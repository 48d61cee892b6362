/* A Cyclone DDS reader of a Punctual service topic (punctual_prediction or
 * punctual_task_accepted), built from the same IDL with Cyclone's idlc: the proof that the
 * wire format is plain DDS and not Fast DDS only.
 * Prints "ready" once its reader exists, "matched" when it has matched a writer, then one
 * line of key=value pairs per received sample; exits 0 after <count> samples, 1 when
 * <timeout_s> passes first (or Cyclone refuses its configuration).
 * Usage: punctual-dds-cyclone-reader <domain> <partition> <count> <timeout_s> [<topic>]
 * Networking comes from CYCLONEDDS_URI: the test sets it to deploy/interop/cyclonedds.xml. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "Punctual.h"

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

/* NaN prints as "nan", which strtod reads back as NaN. */
static void print_task_accepted(const punctual_msg_TaskAccepted *a) {
  printf("task_accepted robot_id=%s task_id=%s environment=%s mode=%d history_count=%u "
         "min_history=%u pat_s=%.17g tat_s=%.17g deadline_s=%.17g expected_total_s=%.17g "
         "auxiliary_count=%u criterion=%d accepted_at_s=%.17g\n",
         a->robot_id, a->task_id, a->environment, (int)a->mode, (unsigned)a->history_count,
         (unsigned)a->min_history, a->pat_s, a->tat_s, a->deadline_s, a->expected_total_s,
         (unsigned)a->auxiliary_count, (int)a->criterion, a->accepted_at_s);
  fflush(stdout);
}

int main(int argc, char **argv) {
  if (argc != 5 && argc != 6) {
    fprintf(stderr, "usage: %s <domain> <partition> <count> <timeout_s> [<topic>]\n", argv[0]);
    return 2;
  }
  const char *topic_name = argc == 6 ? argv[5] : "punctual_prediction";
  const dds_topic_descriptor_t *descriptor = NULL;
  if (strcmp(topic_name, "punctual_prediction") == 0) {
    descriptor = &punctual_msg_Prediction_desc;
  } else if (strcmp(topic_name, "punctual_task_accepted") == 0) {
    descriptor = &punctual_msg_TaskAccepted_desc;
  } else {
    fprintf(stderr, "unknown topic %s\n", topic_name);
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
      dds_create_topic(participant, descriptor, topic_name, NULL, NULL);
  if (topic < 0) {
    fprintf(stderr, "dds_create_topic: %s\n", dds_strretcode(-topic));
    return 1;
  }
  dds_qos_t *sub_qos = dds_create_qos();
  dds_qset_partition1(sub_qos, partition);
  dds_entity_t subscriber = dds_create_subscriber(participant, sub_qos, NULL);
  dds_delete_qos(sub_qos);

  /* The same contract as punctual_output_reader: EXCLUSIVE ownership, as the service's
     output writers (the strongest live service, the leader, owns each robot's samples). */
  dds_qos_t *qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_ownership(qos, DDS_OWNERSHIP_EXCLUSIVE);
  dds_entity_t reader = dds_create_reader(subscriber, topic, qos, NULL);
  dds_delete_qos(qos);
  if (reader < 0) {
    fprintf(stderr, "dds_create_reader: %s\n", dds_strretcode(-reader));
    return 1;
  }
  dds_set_status_mask(reader, DDS_DATA_AVAILABLE_STATUS | DDS_SUBSCRIPTION_MATCHED_STATUS);
  dds_entity_t waitset = dds_create_waitset(participant);
  dds_waitset_attach(waitset, reader, reader);
  printf("ready\n");
  fflush(stdout);

  int received = 0;
  int rc = 1;
  int matched = 0;
  while (received < count) {
    const dds_time_t now = dds_time();
    if (now >= deadline) break;
    dds_waitset_wait(waitset, NULL, 0, deadline - now);
    /* Read (and so reset) the status every time, or the waitset would keep waking up. */
    dds_subscription_matched_status_t match;
    if (dds_get_subscription_matched_status(reader, &match) == DDS_RETCODE_OK && !matched &&
        match.current_count > 0) {
      matched = 1;
      printf("matched\n");
      fflush(stdout);
    }
    void *samples[1] = {NULL};
    dds_sample_info_t infos[1];
    for (;;) {
      samples[0] = NULL;
      const dds_return_t n = dds_take(reader, samples, infos, 1, 1);
      if (n <= 0) break;
      if (infos[0].valid_data) {
        if (descriptor == &punctual_msg_Prediction_desc) {
          print_prediction((const punctual_msg_Prediction *)samples[0]);
        } else {
          print_task_accepted((const punctual_msg_TaskAccepted *)samples[0]);
        }
        ++received;
      }
      dds_return_loan(reader, samples, n);
    }
  }
  if (received >= count) rc = 0;
  dds_delete(participant);
  return rc;
}
