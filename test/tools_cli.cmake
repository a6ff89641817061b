# ctest script: each command must fail with status 2 and name the bad value; one good command
# must succeed, so that a tool that fails on everything does not pass.
file(MAKE_DIRECTORY ${OUT})
function(expect_refused expected)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    message(FATAL_ERROR "'${ARGN}' exited with ${rc}, expected 2\n${out}${err}")
  endif()
  string(FIND "${err}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "'${ARGN}': stderr lacks \"${expected}\":\n${err}")
  endif()
endfunction()

expect_refused("--agents expects an integer, got '12x'" ${GENERATE} --agents 12x --out-dir ${OUT})
expect_refused("--duration expects a number, got 'abc'" ${GENERATE} --duration abc --out-dir ${OUT})
expect_refused("--grid expects BXxBY" ${GENERATE} --grid 3x --out-dir ${OUT})
expect_refused("--seed must be in [0," ${GENERATE} --seed -1 --out-dir ${OUT})
expect_refused("--out-dir needs a value" ${GENERATE} --out-dir)
expect_refused("unknown argument '--agent'" ${GENERATE} --agent 3 --out-dir ${OUT})
expect_refused("--reps must be in [1," ${BENCH} --reps 0)
expect_refused("--reps expects an integer, got '5.5'" ${BENCH} --reps 5.5)
expect_refused("--sizes: bad item '2x'" ${BENCH} --sizes 2x)
expect_refused("--scene-threads: bad item '0'" ${BENCH} --scene-threads 1,0)
expect_refused("--agents expects an integer, got 'many'" ${DEMO} --agents many)
expect_refused("--t expects a number, got '3s'" ${DEMO} --t 3s)
expect_refused("SEED must be an integer" ${RANDOM_WEIGHTS} ${OUT}/w.safetensors 7x)
expect_refused("unknown option --out" ${RANDOM_WEIGHTS} --out ${OUT}/w.safetensors)

# --help prints usage and exits 0, writing no file named --help.
execute_process(COMMAND ${RANDOM_WEIGHTS} --help WORKING_DIRECTORY ${OUT}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "OUT.safetensors" OR EXISTS ${OUT}/--help)
  message(FATAL_ERROR "gohome_random_weights --help (${rc}) printed no usage or wrote a file:\n${out}${err}")
endif()

execute_process(COMMAND ${GENERATE} --layout straight --agents 2 --duration 2 --out-dir ${OUT}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${OUT}/straight_seed0.osm)
  message(FATAL_ERROR "a valid gohome_generate call failed (${rc}):\n${out}${err}")
endif()
