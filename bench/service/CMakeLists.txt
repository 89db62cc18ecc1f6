# Storage foundations of weftd (job store, blob store, result cache). See bench/README.md.
weft_bench(service_storage_bench SOURCES storage_bench.cpp LIBS weft_store weft_cache)
# weftd over loopback: submit and cache-hit latency, throughput, overhead (bench/README.md, "service").
weft_bench(service_bench SOURCES service_bench.cpp LIBS weft_service weft_runner weft_spec spdlog::spdlog)
# The slice cache at the default job size (issue 7): per-slot blobs vs packs (bench/README.md, "service").
weft_bench(slice_cache_bench SOURCES slice_cache_bench.cpp LIBS weft_runner weft_cache)
