# core/accuracy: the cost model (fits on synthetic data with known constants, predictions, ETA)
# and the pilot run of a small thread job.
weft_test(accuracy_test SOURCES cost_model_test.cpp pilot_test.cpp LIBS weft_accuracy weft_thread)
