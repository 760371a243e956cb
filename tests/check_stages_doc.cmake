# Fails when docs/stages.md differs from `tofsim stages --markdown`.
execute_process(COMMAND ${TOFSIM} stages --markdown OUTPUT_VARIABLE generated RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tofsim stages --markdown failed")
endif()
file(READ ${DOC} committed)
if(NOT generated STREQUAL committed)
  message(FATAL_ERROR "docs/stages.md is out of date: run ./build/tofsim stages --markdown > docs/stages.md")
endif()
