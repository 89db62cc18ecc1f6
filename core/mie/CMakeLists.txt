weft_library(mie SOURCES mie.cpp mie_angular.cpp lognormal.cpp DEPS weft_base)
# Complex * and / inline with Smith's range reduction instead of the C99 Annex G library calls
# (__muldc3/__divdc3) that exist to rescue inf/NaN operands: every operand here is finite, and
# the series does several complex divisions per term (about 2x the speed at x <= 20, the
# issue's 5e5 evaluations/s target). No other floating-point semantics change.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fcx-fortran-rules WEFT_HAS_CX_FORTRAN_RULES)
if(WEFT_HAS_CX_FORTRAN_RULES)
  target_compile_options(weft_mie PRIVATE -fcx-fortran-rules)
endif()
