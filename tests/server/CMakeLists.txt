# Service storage: job store, blob store / result cache, task pool (no network needed).
weft_test(job_store_test SOURCES job_store_test.cpp LIBS weft_store SQLite::SQLite3)
