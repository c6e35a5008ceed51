// Teach a reference model from one image, then run the decoupled moment controller on a second
// image (the first one turned by 10 deg about the optical axis and seen 5 % closer), and print
// the camera twist it commands. Only the installed siftservo::servo package is used.
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/visual_servo.hpp"

int main() {
  namespace sv = siftservo::servo;
  // A textured print: random discs, bars and words on grey (any photograph of an object works).
  cv::Mat reference(240, 320, CV_8UC1, cv::Scalar(128));
  cv::RNG rng(7);
  for (int k = 0; k < 120; ++k) {
    const cv::Point c(rng.uniform(20, 300), rng.uniform(20, 220));
    if (k % 3 == 0)
      cv::circle(reference, c, rng.uniform(3, 14), cv::Scalar(rng.uniform(0, 255)), -1, cv::LINE_AA);
    else if (k % 3 == 1)
      cv::rectangle(reference, cv::Rect(c.x, c.y, rng.uniform(4, 24), rng.uniform(3, 10)),
                    cv::Scalar(rng.uniform(0, 255)), -1);
    else
      cv::putText(reference, "SIFT", c, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(rng.uniform(0, 255)), 1, cv::LINE_AA);
  }
  const sv::Intrinsics camera;  // 320 x 240, focal 300 px
  const double z_ref = 0.13;    // camera to the print at the reference pose [m]

  // Teaching without verification views: candidates, ambiguity rejection, no epipolar stage.
  const sv::SiftExtractor extractor;
  const sv::ReferenceModel model = sv::identify_features(reference, camera, z_ref, {}, extractor);

  // The current image: turned by 10 deg about the image centre and 5 % larger (closer).
  cv::Mat current;
  cv::warpAffine(reference, current, cv::getRotationMatrix2D({camera.cx, camera.cy}, 10.0, 1.05), reference.size(),
                 cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  // The pipeline: the model's SIFT settings, matching with its geometric check, the decoupled law.
  sv::VisualServoOptions options;
  options.controller.kind = sv::ControllerKind::kDecoupled;
  sv::VisualServo pipeline(std::make_shared<const sv::ReferenceModel>(model), options);
  const sv::ServoOutput step = pipeline.step(current);
  const sv::MatchResult& matched = step.matched;
  const sv::ControlOutput& out = step.control;
  const auto& v = out.twist.value;
  std::printf("reference model: %zu features; matched %zu; status %s\n", model.features.size(), matched.matches.size(),
              out.diagnostics.status_text().c_str());
  std::printf("twist: T = (%.5f, %.5f, %.5f) m, omega = (%.5f, %.5f, %.5f) rad per step\n", v(0), v(1), v(2), v(3),
              v(4), v(5));
  // The image is closer and turned: the camera should back away (T_z < 0) and turn about z.
  const bool ok = matched.matches.size() >= 20 && v.allFinite() && v(2) < 0.0 && std::abs(v(5)) > 1e-3;
  std::printf("%s\n", ok ? "ok" : "unexpected result");
  return ok ? 0 : 1;
}
