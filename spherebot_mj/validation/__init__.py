"""The validation study: which runs the comparison needs and running them
(:mod:`.study`), then what the stored runs show (:mod:`.analysis`). The report
(:mod:`spherebot_mj.report`) is built from the analysis alone."""
