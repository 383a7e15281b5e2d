"""Videos from stored runs: the scene and overlays drawn per frame (:mod:`.render`,
:mod:`.overlay`), then encoded to MP4 or GIF (:mod:`.encode`). Importing this package
imports no MuJoCo: the GL backend is chosen first (``encode.choose_backend``)."""
