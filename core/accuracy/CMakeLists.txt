# core/accuracy: what accuracy costs in time (issue 7, docs/accuracy.md): the cost model
# (error ~ C / sqrt(N), time ~ a + b N), its fits and predictions, the ETA of a running job, and the
# pilot run behind `weft estimate` / the Estimate RPC.
weft_library(accuracy SOURCES cost_model.cpp pilot.cpp thread_eta.cpp DEPS weft_base weft_thread)
