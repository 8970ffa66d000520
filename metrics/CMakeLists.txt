# Metrics: Embree ray casting, SSME (SPEC 2), closest points, alignment and CD (SPEC 3).
ssme_add_module(ssme_metrics
  PUBLIC_DEPS ssme_core
  PRIVATE_DEPS embree TBB::tbb nanoflann::nanoflann OpenMP::OpenMP_CXX
               opencv::core opencv::imgproc opencv::imgcodecs opencv::video)
