# Service storage: job store, blob store / result cache, task pool (no network needed).
weft_test(job_store_test SOURCES job_store_test.cpp LIBS weft_store SQLite::SQLite3)
weft_test(canonical_test SOURCES canonical_test.cpp LIBS weft_cache)
weft_test(blob_store_test SOURCES blob_store_test.cpp LIBS weft_cache)
weft_test(result_cache_test SOURCES result_cache_test.cpp LIBS weft_cache)
weft_test(task_pool_test SOURCES task_pool_test.cpp LIBS weft_pool)
weft_test(resume_test SOURCES resume_test.cpp LIBS weft_store weft_cache weft_pool)
weft_test(job_store_model_test SOURCES job_store_model_test.cpp LIBS weft_store)
# The slice cache (issue 7): below the service, and through JobManager in-process.
weft_test(slice_cache_test SOURCES slice_cache_test.cpp LIBS weft_runner weft_cache weft_spec weft_test_support)
weft_test(slice_service_test SOURCES slice_service_test.cpp LIBS weft_service weft_spec weft_io)
weft_test(task_checkpoint_test SOURCES task_checkpoint_test.cpp LIBS weft_runner weft_spec)
