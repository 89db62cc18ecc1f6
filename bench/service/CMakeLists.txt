# Storage foundations of weftd (job store, blob store, result cache). See bench/README.md.
weft_bench(service_storage_bench SOURCES storage_bench.cpp LIBS weft_store weft_cache)
