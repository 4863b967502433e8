# The cluster jobs of jobs/ (docs/rollout.md).
# A real single-node Slurm (scripts/slurm_local.sh) running the array job, a
# cancelled and requeued task, and the merge job: label "cluster".
add_test(NAME ClusterJobs.SlurmArrayRequeueAndMerge
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_rollout_test.sh $<TARGET_FILE:twip> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/slurm_rollout_test)
set_tests_properties(ClusterJobs.SlurmArrayRequeueAndMerge PROPERTIES LABELS cluster TIMEOUT 180)
# The Kubernetes Indexed Job against the API's models and the tool's parser,
# and what can be checked of jobs/Dockerfile without a container runtime.
add_test(NAME ClusterJobs.IndexedJobManifestAndDockerfile
         COMMAND ${PROJECT_SOURCE_DIR}/.venv/bin/python ${CMAKE_CURRENT_SOURCE_DIR}/indexed_job_test.py
                 $<TARGET_FILE:twip> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/indexed_job_test)
set_tests_properties(ClusterJobs.IndexedJobManifestAndDockerfile PROPERTIES LABELS cluster TIMEOUT 60)
