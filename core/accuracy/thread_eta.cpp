#include "core/accuracy/thread_eta.h"

#include "core/accuracy/cost_model.h"

namespace weft::accuracy {

double ThreadJobEta(const thread::ThreadProgress& p, const thread::ThreadAccuracy& accuracy) {
  EtaInput in;
  in.photons_done = p.photons_done;
  in.photons_budget = p.photons_budget;
  in.elapsed_s = p.elapsed_s;
  in.error = p.error;
  in.target_error = accuracy.target_error;
  in.time_budget_s = accuracy.time_budget_s;
  return EtaSeconds(in);
}

}  // namespace weft::accuracy
