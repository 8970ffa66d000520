#include "io/krt.h"

#include <cmath>

#include "tests/io/io_test_util.h"

namespace ssme {
namespace {

using testing::TempDir;

// Two cameras in the layout of Multiface's KRT files (facebookresearch/multiface, dataset.py
// load_krt): a name line, 3 rows of K, one row of 5 distortion numbers, 3 rows of [R|t] (world to
// camera, mm), a blank line. Camera 400004 is rotated by 30 degrees about y.
const char* kSample =
    "400002\n"
    "7763.1484375 0.0 1023.46240234375\n"
    "0.0 7763.66943359375 689.7738647460938\n"
    "0.0 0.0 1.0\n"
    "0.0 0.0 0.0 0.0 0.0\n"
    "1.0 0.0 0.0 -12.5\n"
    "0.0 1.0 0.0 30.25\n"
    "0.0 0.0 1.0 1050.0\n"
    "\n"
    "400004\n"
    "7704.5 0.0 1011.0\n"
    "0.0 7705.25 697.5\n"
    "0.0 0.0 1.0\n"
    "-0.1 0.02 0.001 -0.002 0.3\n"
    "0.8660254037844387 0.0 0.5 -500.0\n"
    "0.0 1.0 0.0 20.0\n"
    "-0.5 0.0 0.8660254037844387 950.0\n"
    "\n";

TEST_CASE("ParseKrt reads the Multiface layout", "[krt]") {
  const std::vector<KrtCamera> cams = ParseKrt(kSample, "KRT");
  REQUIRE(cams.size() == 2);
  CHECK(cams[0].name == "400002");
  const PinholeCamera& a = cams[0].camera;
  CHECK(a.fx == 7763.1484375);
  CHECK(a.fy == 7763.66943359375);
  CHECK(a.cx == 1023.46240234375);
  CHECK(a.cy == 689.7738647460938);
  CHECK(a.distortion.IsZero());
  CHECK(a.cam_from_world.rotation == Eigen::Matrix3d::Identity());
  CHECK(a.cam_from_world.translation == Eigen::Vector3d(-12.5, 30.25, 1050.0));
  // The world origin projects to K (t / t_z).
  Eigen::Vector2d pixel;
  REQUIRE(a.Project(Eigen::Vector3d::Zero(), &pixel));
  CHECK(pixel.x() == Approx(7763.1484375 * -12.5 / 1050.0 + 1023.46240234375));
  CHECK(pixel.y() == Approx(7763.66943359375 * 30.25 / 1050.0 + 689.7738647460938));

  CHECK(cams[1].name == "400004");
  const PinholeCamera& b = cams[1].camera;
  CHECK(b.fx == 7704.5);
  CHECK(b.cy == 697.5);
  // k1 k2 p1 p2 k3 in OpenCV order; k4..k6 zero.
  CHECK(b.distortion.coeffs == std::array<double, 8>{-0.1, 0.02, 0.001, -0.002, 0.3, 0, 0, 0});
  CHECK(b.cam_from_world.rotation(0, 2) == 0.5);
  CHECK(b.cam_from_world.rotation(2, 0) == -0.5);
  CHECK(b.cam_from_world.translation == Eigen::Vector3d(-500, 20, 950));
}

TEST_CASE("ParseKrt accepts CRLF, no final blank line and extra blank lines", "[krt]") {
  std::string text = kSample;
  text.pop_back();  // no blank line after the last block
  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  CHECK(ParseKrt(crlf, "KRT").size() == 2);
  CHECK(ParseKrt("\n\n" + std::string(kSample) + "\n\n", "KRT").size() == 2);
}

// kSample with line `line` (1-based) replaced.
std::string WithLine(int line, const std::string& replacement) {
  std::string text = kSample;
  size_t begin = 0;
  for (int i = 1; i < line; ++i) begin = text.find('\n', begin) + 1;
  const size_t end = text.find('\n', begin);
  return text.replace(begin, end - begin, replacement);
}

TEST_CASE("ParseKrt errors name the file and line", "[krt]") {
  CHECK_INPUT_ERROR(ParseKrt("", "KRT"), "KRT: no cameras (empty KRT file)");
  CHECK_INPUT_ERROR(ParseKrt("\n \n", "KRT"), "KRT: no cameras");
  CHECK_INPUT_ERROR(ParseKrt("400002\n1 0 0\n0 1 0\n", "KRT"),
                    "KRT:4: file ends inside the block of camera '400002': missing row 3 of K");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(5, ""), "KRT"),
                    "KRT:5: camera '400002': missing distortion (k1 k2 p1 p2 k3) (blank line)");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(3, "0.0 7763.6"), "KRT"),
                    "KRT:3: camera '400002': row 2 of K has 2 numbers, expected 3");
  CHECK_INPUT_ERROR(
      ParseKrt(WithLine(5, "0 0 0 0"), "KRT"),
      "KRT:5: camera '400002': distortion (k1 k2 p1 p2 k3) has 4 numbers, expected 5");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(7, "0.0 1.0 0.0 30.25 1"), "KRT"),
                    "KRT:7: camera '400002': row 2 of [R|t] has more than 4 numbers");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(8, "0.0 0.0 1.0 nan"), "KRT"),
                    "KRT:8: camera '400002': row 3 of [R|t]: 'nan' is not finite");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(8, "0.0 0.0 1.0 1e999"), "KRT"),
                    "KRT:8: camera '400002': row 3 of [R|t]: '1e999' is out of range");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(8, "0.0 0.0 1.0 10x"), "KRT"), "'10x' is not a number");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(2, "7763.1 0.5 1023.4"), "KRT"),
                    "KRT:2: camera '400002': K has non-zero skew K[0][1] = 0.5");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(4, "0.0 0.0 2.0"), "KRT"),
                    "KRT:4: camera '400002': third row of K is (0 0 2), expected (0 0 1)");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(2, "-7763.1 0.0 1023.4"), "KRT"),
                    "focal lengths must be positive");
  // Scaled R (not orthonormal) and a reflection (det -1).
  CHECK_INPUT_ERROR(ParseKrt(WithLine(6, "1.01 0.0 0.0 -12.5"), "KRT"),
                    "KRT:6: camera '400002': R is not a rotation");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(6, "-1.0 0.0 0.0 -12.5"), "KRT"), "det R = -1");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(10, "400002"), "KRT"),
                    "KRT:10: duplicate camera '400002' (first defined on line 1)");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(10, "400 004"), "KRT"),
                    "KRT:10: camera name '400 004' contains whitespace");
  CHECK_INPUT_ERROR(ParseKrt(WithLine(9, "extra"), "KRT"),
                    "KRT:9: expected a blank line after the block of camera '400002'");
}

TEST_CASE("WriteKrt -> ReadKrt is exact", "[krt]") {
  TempDir dir;
  std::vector<KrtCamera> cams = ParseKrt(kSample, "KRT");
  cams[0].camera.fx = 1.0 / 3.0;  // needs 17 significant digits
  cams[0].camera.cam_from_world.translation.z() = 1e-17;
  const std::string path = dir.File("KRT");
  WriteKrt(path, cams);
  const std::vector<KrtCamera> back = ReadKrt(path);
  REQUIRE(back.size() == 2);
  for (size_t i = 0; i < 2; ++i) {
    const PinholeCamera& a = cams[i].camera;
    const PinholeCamera& b = back[i].camera;
    CHECK(back[i].name == cams[i].name);
    CHECK(a.fx == b.fx);
    CHECK(a.fy == b.fy);
    CHECK(a.cx == b.cx);
    CHECK(a.cy == b.cy);
    CHECK(a.distortion.coeffs == b.distortion.coeffs);
    CHECK(a.cam_from_world.rotation == b.cam_from_world.rotation);
    CHECK(a.cam_from_world.translation == b.cam_from_world.translation);
  }
  // 9 lines per block plus the blank line.
  const std::string text = testing::ReadAll(path);
  CHECK(std::count(text.begin(), text.end(), '\n') == 18);
  CHECK(text.substr(0, 7) == "400002\n");

  cams[1].camera.distortion.coeffs[5] = 0.1;
  CHECK_INPUT_ERROR(WriteKrt(path, cams), "camera '400004' has k4..k6 distortion");
  CHECK_INPUT_ERROR(ReadKrt(dir.File("nope")), "nope: no such file");
}

}  // namespace
}  // namespace ssme
