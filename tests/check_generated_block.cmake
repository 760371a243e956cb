# Fails when a generated block of a document differs from what tofsim prints for it: for each
# GENERATOR in GENERATORS (a tofsim command line without --markdown, e.g. "keys sensor"), the
# lines between "<!-- generated: tofsim GENERATOR --markdown ..." and the next
# "<!-- end of generated -->" must equal `tofsim GENERATOR --markdown` (the key tables of
# docs/scene-format.md, the channel tables of docs/output.md: from the lists the code uses).
file(READ ${DOC} committed)
foreach(generator ${GENERATORS})
  separate_arguments(arguments UNIX_COMMAND "${generator}")
  execute_process(COMMAND ${TOFSIM} ${arguments} --markdown OUTPUT_VARIABLE generated RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tofsim ${generator} --markdown failed")
  endif()
  string(FIND "${committed}" "<!-- generated: tofsim ${generator} --markdown" begin)
  if(begin EQUAL -1)
    message(FATAL_ERROR "${DOC} has no generated block for tofsim ${generator}")
  endif()
  string(SUBSTRING "${committed}" ${begin} -1 rest)
  string(FIND "${rest}" "\n" first_newline)
  string(FIND "${rest}" "<!-- end of generated -->" end)
  math(EXPR body_begin "${first_newline} + 1")
  math(EXPR body_length "${end} - ${body_begin}")
  string(SUBSTRING "${rest}" ${body_begin} ${body_length} block)
  if(NOT generated STREQUAL block)
    message(FATAL_ERROR "${DOC}: the block of tofsim ${generator} is out of date: paste ./build/tofsim ${generator} --markdown into it")
  endif()
endforeach()
