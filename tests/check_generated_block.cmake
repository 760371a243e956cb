# Fails when a generated block of a document differs from what tofsim prints for it: for each
# TABLE in TABLES, the lines between "<!-- generated: tofsim keys TABLE --markdown ..." and the
# next "<!-- end of generated -->" must equal `tofsim keys TABLE --markdown` (the key tables
# of docs/scene-format.md, from the lists the reader and meta.json use).
file(READ ${DOC} committed)
foreach(table ${TABLES})
  execute_process(COMMAND ${TOFSIM} keys ${table} --markdown OUTPUT_VARIABLE generated RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tofsim keys ${table} --markdown failed")
  endif()
  string(FIND "${committed}" "<!-- generated: tofsim keys ${table} --markdown" begin)
  if(begin EQUAL -1)
    message(FATAL_ERROR "${DOC} has no generated block for tofsim keys ${table}")
  endif()
  string(SUBSTRING "${committed}" ${begin} -1 rest)
  string(FIND "${rest}" "\n" first_newline)
  string(FIND "${rest}" "<!-- end of generated -->" end)
  math(EXPR body_begin "${first_newline} + 1")
  math(EXPR body_length "${end} - ${body_begin}")
  string(SUBSTRING "${rest}" ${body_begin} ${body_length} block)
  if(NOT generated STREQUAL block)
    message(FATAL_ERROR "${DOC}: the [${table}] key table is out of date: paste ./build/tofsim keys ${table} --markdown into its block")
  endif()
endforeach()
