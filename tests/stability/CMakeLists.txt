# Hard cases stay numerically stable (issue 7; docs/stability.md). stability_test: the quick cases
# (seconds); stability_slow_test: the long random walks against the exact half-space limit.
weft_test(stability_test
          SOURCES thread_stability_test.cpp mie_stability_test.cpp optics_stability_test.cpp
                  spectral_stability_test.cpp geometry_stability_test.cpp
          LIBS weft_fuzz_checks weft_spec weft_thread weft_weave weft_optics weft_medium weft_mie
               weft_spectral weft_brdf weft_base)
weft_test(stability_slow_test
          SOURCES long_walk_test.cpp
          LIBS weft_thread weft_transport weft_brdf weft_base
          LABELS slow)
