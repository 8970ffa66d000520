#pragma once

// The test reference for projection is OpenCV's own cv::projectPoints / cv::undistortPoints
// (calib3d). Debian's libopencv-calib3d-dev drags in highgui and Qt, which the project does not
// otherwise need; the runtime library libopencv-calib3d406 comes with libopencv-video406 anyway.
// These are the exact declarations of OpenCV 4.6's opencv2/calib3d.hpp.

#include <opencv2/core.hpp>

namespace cv {
CV_EXPORTS_W void projectPoints(InputArray objectPoints, InputArray rvec, InputArray tvec,
                                InputArray cameraMatrix, InputArray distCoeffs,
                                OutputArray imagePoints, OutputArray jacobian = noArray(),
                                double aspectRatio = 0);
CV_EXPORTS_AS(undistortPointsIter)
void undistortPoints(InputArray src, OutputArray dst, InputArray cameraMatrix,
                     InputArray distCoeffs, InputArray R, InputArray P, TermCriteria criteria);
}  // namespace cv
