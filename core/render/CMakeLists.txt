# render: the renderer-facing result API (RenderBrdf: Eval, EvalRgb, Sample, Pdf). No gRPC.
weft_library(render SOURCES render_brdf.cpp DEPS weft_brdf weft_io weft_spectral)
