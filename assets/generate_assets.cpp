// Deterministic generator of the textured objects and the table (OBJ + MTL + PNG).
//
// Usage: siftservo_make_assets OUTPUT_DIR
// Writes NAME.obj, NAME.mtl, NAME.png per object and catalog.txt, one line per object:
//   name kind size_x size_y size_z mass_kg view role
// with sizes in metres (bounding box, model origin at its centre, Z up), `view` the face to look
// at for a textured view (+z: from above, -y: from the front), role target|distractor|table.
// Textures imitate packaging: brand names and text, logos, shapes, barcodes, photo-like
// gradients; all drawing is seeded from the object's name, so the output is the same every run.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

std::uint64_t seed_of(const std::string& name) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : name) h = (h ^ c) * 1099511628211ULL;
  return h;
}

// ------------------------------------------------------------------------------------------
// Drawing.

struct Palette {
  cv::Scalar base, second, accent, ink;
};

cv::Scalar jitter(cv::RNG& rng, const cv::Scalar& c, int amount) {
  return {std::clamp(c[0] + rng.uniform(-amount, amount), 0.0, 255.0),
          std::clamp(c[1] + rng.uniform(-amount, amount), 0.0, 255.0),
          std::clamp(c[2] + rng.uniform(-amount, amount), 0.0, 255.0)};
}

/// Vertical two-colour gradient with a soft radial highlight: the "printed photo" background.
void gradient(cv::Mat& face, const cv::Scalar& top, const cv::Scalar& bottom, cv::RNG& rng) {
  const double hx = rng.uniform(0.2, 0.8) * face.cols;
  const double hy = rng.uniform(0.2, 0.6) * face.rows;
  const double radius = 0.6 * std::max(face.cols, face.rows);
  for (int r = 0; r < face.rows; ++r) {
    const double s = face.rows > 1 ? static_cast<double>(r) / (face.rows - 1) : 0.0;
    for (int c = 0; c < face.cols; ++c) {
      const double d = std::hypot(c - hx, r - hy) / radius;
      const double glow = 60.0 * std::exp(-3.0 * d * d);
      cv::Vec3b& p = face.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<unsigned char>((1 - s) * top[k] + s * bottom[k] + glow);
    }
  }
}

const std::array<const char*, 40> kWords = {
    "whole",    "grain",   "natural",     "organic", "fresh", "crispy", "golden",  "honey", "vitamin", "fibre",
    "energy",   "protein", "calcium",     "iron",    "sugar", "salt",   "serving", "daily", "value",   "recipe",
    "original", "classic", "family",      "size",    "net",   "weight", "store",   "cool",  "dry",     "place",
    "best",     "before",  "ingredients", "wheat",   "oats",  "corn",   "rice",    "milk",  "cocoa",   "fruit"};

/// Paragraphs of small text, like ingredients and nutrition panels.
void small_text(cv::Mat& face, cv::Rect area, cv::RNG& rng, const cv::Scalar& ink, double scale) {
  area &= cv::Rect(0, 0, face.cols, face.rows);
  const int line_height = std::max(6, static_cast<int>(22 * scale));
  for (int y = area.y + line_height; y < area.y + area.height; y += line_height) {
    std::string line;
    int width = 0;
    while (true) {
      std::string word = kWords[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(kWords.size())))];
      if (rng.uniform(0, 4) == 0) word[0] = static_cast<char>(std::toupper(word[0]));
      if (rng.uniform(0, 6) == 0) {
        word.append(" ");
        word.append(std::to_string(rng.uniform(1, 999)));
        word.append("g");
      }
      std::string candidate = line;
      if (!candidate.empty()) candidate.append(" ");
      candidate.append(word);
      int base = 0;
      const cv::Size size =
          cv::getTextSize(candidate, cv::FONT_HERSHEY_SIMPLEX, scale, std::max(1, static_cast<int>(2 * scale)), &base);
      if (size.width > area.width) break;
      line = std::move(candidate);
      width = size.width;
    }
    (void)width;
    cv::putText(face, line, {area.x, y}, cv::FONT_HERSHEY_SIMPLEX, scale, ink, std::max(1, static_cast<int>(2 * scale)),
                cv::LINE_AA);
  }
}

/// Big brand text fitted into a box.
void title(cv::Mat& face, const std::string& text, cv::Rect area, const cv::Scalar& ink, const cv::Scalar& outline,
           int font) {
  int base = 0;
  const cv::Size unit = cv::getTextSize(text, font, 1.0, 2, &base);
  const double scale =
      std::min(area.width / static_cast<double>(unit.width), area.height / static_cast<double>(unit.height + base));
  const int thickness = std::max(2, static_cast<int>(scale * 2.2));
  const cv::Size size = cv::getTextSize(text, font, scale, thickness, &base);
  const cv::Point origin(area.x + (area.width - size.width) / 2, area.y + (area.height + size.height) / 2);
  cv::putText(face, text, origin, font, scale, outline, thickness + std::max(3, thickness / 2), cv::LINE_AA);
  cv::putText(face, text, origin, font, scale, ink, thickness, cv::LINE_AA);
}

/// A round badge with initials and a star: the logo.
void logo(cv::Mat& face, cv::Point centre, int radius, const Palette& p, const std::string& initials) {
  cv::circle(face, centre, radius, p.ink, -1, cv::LINE_AA);
  cv::circle(face, centre, radius * 9 / 10, p.accent, -1, cv::LINE_AA);
  cv::circle(face, centre, radius * 7 / 10, p.base, std::max(2, radius / 12), cv::LINE_AA);
  std::vector<cv::Point> star;
  for (int i = 0; i < 10; ++i) {
    const double a = -kPi / 2 + i * kPi / 5;
    const double rr = (i % 2 == 0 ? 0.35 : 0.15) * radius;
    star.emplace_back(centre.x + static_cast<int>(rr * std::cos(a)),
                      centre.y - radius / 3 + static_cast<int>(rr * std::sin(a)));
  }
  cv::fillPoly(face, std::vector<std::vector<cv::Point>>{star}, p.second, cv::LINE_AA);
  title(face, initials, {centre.x - radius / 2, centre.y, radius, radius / 2}, p.ink, p.base, cv::FONT_HERSHEY_TRIPLEX);
}

void barcode(cv::Mat& face, cv::Rect area, cv::RNG& rng) {
  area &= cv::Rect(0, 0, face.cols, face.rows);
  cv::rectangle(face, area, cv::Scalar(255, 255, 255), -1);
  int x = area.x + area.width / 12;
  const int unit = std::max(1, area.width / 95);
  while (x < area.x + area.width * 11 / 12) {
    const int w = unit * rng.uniform(1, 4);
    if (rng.uniform(0, 2) == 0)
      cv::rectangle(face, cv::Rect(x, area.y + area.height / 10, w, area.height * 7 / 10), cv::Scalar(0, 0, 0), -1);
    x += w;
  }
  cv::putText(face, std::to_string(rng.uniform(100000, 999999)) + std::to_string(rng.uniform(100000, 999999)),
              {area.x + area.width / 8, area.y + area.height * 97 / 100}, cv::FONT_HERSHEY_SIMPLEX, area.width / 420.0,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

/// A "photo" of the product: soft coloured blobs, then many small flakes and highlights.
void product_photo(cv::Mat& face, cv::Rect area, cv::RNG& rng, const Palette& p) {
  area &= cv::Rect(0, 0, face.cols, face.rows);
  cv::Mat roi = face(area);
  cv::Mat layer = roi.clone();
  for (int i = 0; i < 14; ++i) {
    const cv::Point c(rng.uniform(0, roi.cols), rng.uniform(0, roi.rows));
    const cv::Size axes(rng.uniform(roi.cols / 8, roi.cols / 3), rng.uniform(roi.rows / 8, roi.rows / 3));
    cv::ellipse(layer, c, axes, rng.uniform(0, 180), 0, 360, jitter(rng, i % 2 ? p.second : p.accent, 50), -1);
  }
  const int blur = (std::max(3, roi.cols / 20)) | 1;
  cv::GaussianBlur(layer, layer, cv::Size(blur, blur), 0);
  const int flakes = roi.cols * roi.rows / 260;
  for (int i = 0; i < flakes; ++i) {
    const cv::Point c(rng.uniform(0, roi.cols), rng.uniform(0, roi.rows));
    const int a = rng.uniform(3, std::max(4, roi.cols / 22));
    const cv::Scalar colour = jitter(rng, rng.uniform(0, 3) == 0 ? p.base : cv::Scalar(70, 160, 220), 60);
    cv::ellipse(layer, c, cv::Size(a, std::max(2, a * rng.uniform(3, 10) / 10)), rng.uniform(0, 180), 0, 360, colour,
                -1, cv::LINE_AA);
    cv::ellipse(layer, c, cv::Size(a, std::max(2, a / 2)), rng.uniform(0, 180), 0, 360, colour * 0.6, 1, cv::LINE_AA);
  }
  cv::GaussianBlur(layer, layer, cv::Size(3, 3), 0);
  layer.copyTo(roi);
  cv::rectangle(face, area, p.ink, std::max(2, area.width / 100));
}

void scatter_shapes(cv::Mat& face, cv::RNG& rng, const Palette& p, int count) {
  for (int i = 0; i < count; ++i) {
    const cv::Point c(rng.uniform(0, face.cols), rng.uniform(0, face.rows));
    const int size = rng.uniform(std::max(4, face.cols / 60), std::max(6, face.cols / 14));
    const cv::Scalar colour = jitter(rng, i % 3 == 0 ? p.accent : (i % 3 == 1 ? p.second : p.ink), 40);
    switch (rng.uniform(0, 4)) {
      case 0:
        cv::circle(face, c, size, colour, -1, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(face, cv::Rect(c.x, c.y, size, size * 2 / 3), colour, -1);
        break;
      case 2: {
        std::vector<cv::Point> tri{c, {c.x + size, c.y}, {c.x + size / 2, c.y - size}};
        cv::fillPoly(face, std::vector<std::vector<cv::Point>>{tri}, colour, cv::LINE_AA);
        break;
      }
      default:
        cv::circle(face, c, size, colour, std::max(2, size / 5), cv::LINE_AA);
        break;
    }
  }
}

struct Design {
  std::string brand;
  std::string product;
  Palette palette;
  int font = cv::FONT_HERSHEY_DUPLEX;
};

/// Front of a package: gradient, shapes, brand, logo, photo, claims.
void draw_front(cv::Mat& face, const Design& d, cv::RNG& rng) {
  const Palette& p = d.palette;
  gradient(face, p.base, p.second, rng);
  scatter_shapes(face, rng, p, 40);
  const int W = face.cols;
  const int H = face.rows;
  const bool tall = H > W;
  const cv::Rect brand_area =
      tall ? cv::Rect(W / 10, H / 30, W * 8 / 10, H / 7) : cv::Rect(W / 4, H / 20, W * 7 / 10, H / 4);
  cv::rectangle(face, brand_area + cv::Size(W / 40, H / 60) - cv::Point(W / 80, H / 120), p.accent, -1);
  title(face, d.brand, brand_area, p.ink, p.base, d.font);
  const int logo_r = std::min(W, H) / 8;
  logo(face, tall ? cv::Point(W - logo_r * 5 / 4, H * 2 / 9 + logo_r) : cv::Point(logo_r * 5 / 4, logo_r * 5 / 4),
       logo_r, p, d.brand.substr(0, 2));
  const cv::Rect photo =
      tall ? cv::Rect(W / 12, H * 2 / 5, W * 10 / 12, H * 2 / 5) : cv::Rect(W / 4, H * 2 / 5, W * 7 / 10, H * 2 / 5);
  product_photo(face, photo, rng, p);
  title(face, d.product,
        tall ? cv::Rect(W / 8, H * 5 / 17, W * 3 / 4, H / 12) : cv::Rect(W / 4, H * 17 / 50, W / 2, H / 14), p.second,
        p.ink, cv::FONT_HERSHEY_COMPLEX);
  small_text(face,
             tall ? cv::Rect(W / 12, H * 83 / 100, W * 10 / 12, H / 7) : cv::Rect(W / 40, H * 2 / 5, W / 5, H * 3 / 5),
             rng, p.ink, std::max(0.35, W / 1500.0));
  // Claim burst.
  const cv::Point burst(tall ? W / 5 : W * 9 / 10, tall ? H * 3 / 10 : H / 5);
  std::vector<cv::Point> rays;
  const int rb = std::min(W, H) / 10;
  for (int i = 0; i < 24; ++i) {
    const double a = i * kPi / 12;
    const double rr = (i % 2 ? 0.75 : 1.0) * rb;
    rays.emplace_back(burst.x + static_cast<int>(rr * std::cos(a)), burst.y + static_cast<int>(rr * std::sin(a)));
  }
  cv::fillPoly(face, std::vector<std::vector<cv::Point>>{rays}, p.accent, cv::LINE_AA);
  title(face, std::to_string(rng.uniform(10, 60)) + "%", {burst.x - rb / 2, burst.y - rb / 3, rb, rb * 2 / 3}, p.ink,
        p.accent, cv::FONT_HERSHEY_SIMPLEX);
}

/// Back or side of a package: text panels, a nutrition table, a barcode, a small logo.
void draw_panel(cv::Mat& face, const Design& d, cv::RNG& rng) {
  const Palette& p = d.palette;
  gradient(face, jitter(rng, p.base, 20), p.second, rng);
  scatter_shapes(face, rng, p, 12);
  const int W = face.cols;
  const int H = face.rows;
  title(face, d.brand, {W / 10, H / 40, W * 8 / 10, std::max(8, H / 10)}, p.ink, p.base, d.font);
  const cv::Rect table(W / 12, H / 6, W * 10 / 12, H / 3);
  cv::rectangle(face, table, cv::Scalar(250, 250, 250), -1);
  small_text(face, table, rng, cv::Scalar(20, 20, 20), std::max(0.3, W / 1400.0));
  for (int y = table.y; y < table.y + table.height; y += std::max(6, table.height / 8))
    cv::line(face, {table.x, y}, {table.x + table.width, y}, p.ink, 1);
  small_text(face, {W / 12, H / 2 + H / 20, W * 10 / 12, H / 4}, rng, p.ink, std::max(0.3, W / 1400.0));
  if (W > 40 && H > 40) barcode(face, {W / 3, H * 8 / 10, W / 3, H / 7}, rng);
  const int r = std::min(W, H) / 9;
  if (r > 6) logo(face, {W - r * 3 / 2, H * 8 / 10 + r / 2}, r, p, d.brand.substr(0, 2));
}

/// Wood-grain table top with knots and printed marks.
cv::Mat wood(int W, int H, cv::RNG& rng) {
  cv::Mat img(H, W, CV_8UC3);
  for (int r = 0; r < H; ++r)
    for (int c = 0; c < W; ++c) {
      const double g = std::sin(0.06 * r + 3.0 * std::sin(0.004 * c + 0.01 * r)) * 0.5 + 0.5;
      const double fine = std::sin(0.9 * r + 0.7 * std::sin(0.05 * c));
      img.at<cv::Vec3b>(r, c) = cv::Vec3b(cv::saturate_cast<unsigned char>(40 + 30 * g + 6 * fine),
                                          cv::saturate_cast<unsigned char>(80 + 40 * g + 8 * fine),
                                          cv::saturate_cast<unsigned char>(120 + 50 * g + 10 * fine));
    }
  for (int i = 0; i < 25; ++i) {
    const cv::Point c(rng.uniform(0, W), rng.uniform(0, H));
    const int a = rng.uniform(6, 20);
    cv::ellipse(img, c, {a * 2, a}, 0, 0, 360, cv::Scalar(30, 55, 90), 2, cv::LINE_AA);
    cv::ellipse(img, c, {a, a / 2}, 0, 0, 360, cv::Scalar(25, 45, 75), -1, cv::LINE_AA);
  }
  cv::Mat noise(H, W, CV_8UC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 6);
  cv::add(img, noise, img);
  return img;
}

// ------------------------------------------------------------------------------------------
// Geometry, written as OBJ (v up texture coordinates) with one material.

struct Mesh {
  std::vector<cv::Vec3d> v, n;
  std::vector<cv::Vec2d> uv;  ///< (s, t), t = 0 at the top row of the texture
  std::vector<std::array<int, 3>> f;
  int add(const cv::Vec3d& p, const cv::Vec3d& normal, const cv::Vec2d& st) {
    v.push_back(p);
    n.push_back(normal);
    uv.push_back(st);
    return static_cast<int>(v.size()) - 1;
  }
};

/// Box of size (sx, sy, sz) centred at the origin; `face_rect[i]` is the texture rectangle of
/// face i in pixels (order -y, +x, +y, -x, +z, -z), each seen from outside with its image upright
/// (+z up for the sides; for the top, +y up; for the bottom, -y up).
Mesh box_mesh(double sx, double sy, double sz, const std::array<cv::Rect2d, 6>& face_rect, cv::Size tex) {
  Mesh m;
  const double hx = sx / 2, hy = sy / 2, hz = sz / 2;
  // For each face: corner positions in order top-left, top-right, bottom-right, bottom-left as seen.
  const std::array<std::array<cv::Vec3d, 4>, 6> corners = {{
      {{{-hx, -hy, hz}, {hx, -hy, hz}, {hx, -hy, -hz}, {-hx, -hy, -hz}}},
      {{{hx, -hy, hz}, {hx, hy, hz}, {hx, hy, -hz}, {hx, -hy, -hz}}},
      {{{hx, hy, hz}, {-hx, hy, hz}, {-hx, hy, -hz}, {hx, hy, -hz}}},
      {{{-hx, hy, hz}, {-hx, -hy, hz}, {-hx, -hy, -hz}, {-hx, hy, -hz}}},
      {{{-hx, hy, hz}, {hx, hy, hz}, {hx, -hy, hz}, {-hx, -hy, hz}}},
      {{{-hx, -hy, -hz}, {hx, -hy, -hz}, {hx, hy, -hz}, {-hx, hy, -hz}}},
  }};
  const std::array<cv::Vec3d, 6> normals = {{{0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, 0, 1}, {0, 0, -1}}};
  for (int i = 0; i < 6; ++i) {
    const cv::Rect2d& r = face_rect[static_cast<std::size_t>(i)];
    const std::array<cv::Vec2d, 4> st = {
        {{r.x, r.y}, {r.x + r.width, r.y}, {r.x + r.width, r.y + r.height}, {r.x, r.y + r.height}}};
    int idx[4];
    for (int k = 0; k < 4; ++k)
      idx[k] =
          m.add(corners[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)], normals[static_cast<std::size_t>(i)],
                {st[static_cast<std::size_t>(k)][0] / tex.width, st[static_cast<std::size_t>(k)][1] / tex.height});
    // Counter-clockwise seen from outside: tl, bl, br and tl, br, tr.
    m.f.push_back({idx[0], idx[3], idx[2]});
    m.f.push_back({idx[0], idx[2], idx[1]});
  }
  return m;
}

/// Surface of revolution about z: profile (r, z) from bottom to top; texture s around (front,
/// -y, at s = 0.5), t from `t_top` (top) to `t_bottom` along z. Closed with flat caps.
Mesh lathe_mesh(const std::vector<cv::Vec2d>& profile, int segments, double t_top, double t_bottom, cv::Rect2d top_cap,
                cv::Rect2d bottom_cap, cv::Size tex) {
  Mesh m;
  const double z0 = profile.front()[1];
  const double z1 = profile.back()[1];
  const auto ring_start = [&](std::size_t k) { return static_cast<int>(k * static_cast<std::size_t>(segments + 1)); };
  for (std::size_t k = 0; k < profile.size(); ++k) {
    const double r = profile[k][0];
    const double z = profile[k][1];
    const std::size_t a = k == 0 ? 0 : k - 1;
    const std::size_t b = k + 1 < profile.size() ? k + 1 : k;
    const double dr = profile[b][0] - profile[a][0];
    const double dz = profile[b][1] - profile[a][1];
    for (int j = 0; j <= segments; ++j) {
      const double s = static_cast<double>(j) / segments;
      const double theta = kPi / 2 + 2 * kPi * s;  // seam at the back (+y)
      const double c = std::cos(theta), sn = std::sin(theta);
      cv::Vec3d normal(dz * c, dz * sn, -dr);
      normal /= cv::norm(normal);
      m.add({r * c, r * sn, z}, normal, {s, t_top + (t_bottom - t_top) * (z1 - z) / (z1 - z0)});
    }
  }
  for (std::size_t k = 0; k + 1 < profile.size(); ++k)
    for (int j = 0; j < segments; ++j) {
      const int a = ring_start(k) + j, b = a + 1, c = ring_start(k + 1) + j, d = c + 1;
      m.f.push_back({a, b, d});
      m.f.push_back({a, d, c});
    }
  // Caps: fans with texture from a disc drawn in cap rectangles.
  for (int cap = 0; cap < 2; ++cap) {
    const bool top = cap == 0;
    const double r = top ? profile.back()[0] : profile.front()[0];
    const double z = top ? z1 : z0;
    const cv::Rect2d& rect = top ? top_cap : bottom_cap;
    const cv::Vec3d normal(0, 0, top ? 1 : -1);
    const auto st = [&](double x, double y) {
      const double u = rect.x + rect.width * (0.5 + 0.5 * x / r);
      const double v = rect.y + rect.height * (0.5 - 0.5 * (top ? y : -y) / r);
      return cv::Vec2d(u / tex.width, v / tex.height);
    };
    const int centre = m.add({0, 0, z}, normal, st(0, 0));
    const int first = static_cast<int>(m.v.size());
    for (int j = 0; j <= segments; ++j) {
      const double theta = 2 * kPi * j / segments;
      const double x = r * std::cos(theta), y = r * std::sin(theta);
      m.add({x, y, z}, normal, st(x, y));
    }
    for (int j = 0; j < segments; ++j) {
      if (top)
        m.f.push_back({centre, first + j, first + j + 1});
      else
        m.f.push_back({centre, first + j + 1, first + j});
    }
  }
  return m;
}

void write_obj(const std::filesystem::path& dir, const std::string& name, const Mesh& m, const cv::Mat& texture,
               double shininess, double specular) {
  {
    std::ofstream mtl(dir / (name + ".mtl"));
    mtl << "# generated by siftservo_make_assets\nnewmtl " << name << "\nKa 1 1 1\nKd 1 1 1\nKs " << specular << ' '
        << specular << ' ' << specular << "\nNs " << shininess << "\nd 1\nillum 2\nmap_Kd " << name << ".png\n";
  }
  std::ofstream obj(dir / (name + ".obj"));
  obj.setf(std::ios::fixed);
  obj.precision(6);
  obj << "# generated by siftservo_make_assets; metres, Z up\nmtllib " << name << ".mtl\no " << name << "\n";
  for (const auto& p : m.v) obj << "v " << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  for (const auto& t : m.uv) obj << "vt " << t[0] << ' ' << 1.0 - t[1] << '\n';
  for (const auto& n : m.n) obj << "vn " << n[0] << ' ' << n[1] << ' ' << n[2] << '\n';
  obj << "usemtl " << name << "\ns off\n";
  for (const auto& f : m.f) {
    obj << 'f';
    for (int i : f) obj << ' ' << i + 1 << '/' << i + 1 << '/' << i + 1;
    obj << '\n';
  }
  cv::imwrite((dir / (name + ".png")).string(), texture, {cv::IMWRITE_PNG_COMPRESSION, 6});
}

// ------------------------------------------------------------------------------------------
// Objects.

constexpr double kPixelsPerMetre = 4000.0;  // 4 px/mm on every printed face

struct CatalogEntry {
  std::string name, kind;
  double sx, sy, sz, mass;
  std::string view, role;
};

CatalogEntry make_box(const std::filesystem::path& dir, const std::string& name, double sx, double sy, double sz,
                      double mass, const Design& design, const std::string& role) {
  cv::RNG rng(seed_of(name));
  const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
  const int X = px(sx), Y = px(sy), Z = px(sz);
  cv::Mat tex(2 * Y + Z, 2 * (X + Y), CV_8UC3, design.palette.base);
  const std::array<cv::Rect, 6> rects = {
      {{0, Y, X, Z}, {X, Y, Y, Z}, {X + Y, Y, X, Z}, {2 * X + Y, Y, Y, Z}, {0, 0, X, Y}, {0, Y + Z, X, Y}}};
  cv::Mat front = tex(rects[0]);
  draw_front(front, design, rng);
  for (int i = 1; i < 6; ++i) {
    cv::Mat face = tex(rects[static_cast<std::size_t>(i)]);
    draw_panel(face, design, rng);
  }
  std::array<cv::Rect2d, 6> rd;
  for (int i = 0; i < 6; ++i) rd[static_cast<std::size_t>(i)] = rects[static_cast<std::size_t>(i)];
  write_obj(dir, name, box_mesh(sx, sy, sz, rd, tex.size()), tex, 30, 0.25);
  return {name, "box", sx, sy, sz, mass, "-y", role};
}

/// A book lying flat: the cover on top (+z), page edges on three sides, the spine at -x.
CatalogEntry make_book(const std::filesystem::path& dir, const std::string& name, double sx, double sy, double sz,
                       double mass, const Design& design) {
  cv::RNG rng(seed_of(name));
  const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
  const int X = px(sx), Y = px(sy), Z = px(sz);
  cv::Mat tex(2 * Y + Z, 2 * (X + Y), CV_8UC3, cv::Scalar(235, 240, 245));
  const std::array<cv::Rect, 6> rects = {
      {{0, Y, X, Z}, {X, Y, Y, Z}, {X + Y, Y, X, Z}, {2 * X + Y, Y, Y, Z}, {0, 0, X, Y}, {0, Y + Z, X, Y}}};
  // Cover: gradient, a framed illustration, the title and the author.
  cv::Mat cover = tex(rects[4]);
  const Palette& p = design.palette;
  gradient(cover, p.base, p.second, rng);
  scatter_shapes(cover, rng, p, 30);
  title(cover, design.brand, {X / 12, Y / 20, X * 10 / 12, Y / 8}, p.ink, p.accent, design.font);
  product_photo(cover, {X / 8, Y / 4, X * 3 / 4, Y * 2 / 5}, rng, p);
  title(cover, design.product, {X / 6, Y * 7 / 10, X * 2 / 3, Y / 14}, p.accent, p.ink, cv::FONT_HERSHEY_COMPLEX);
  small_text(cover, {X / 10, Y * 8 / 10, X * 8 / 10, Y / 7}, rng, p.ink, 0.6);
  logo(cover, {X * 5 / 6, Y * 9 / 10}, X / 14, p, "PB");
  // Back cover with a blurb and a barcode.
  cv::Mat back = tex(rects[5]);
  gradient(back, p.second, p.base, rng);
  small_text(back, {X / 10, Y / 10, X * 8 / 10, Y / 2}, rng, p.ink, 0.7);
  barcode(back, {X / 2, Y * 3 / 4, X / 3, Y / 8}, rng);
  // Page edges: fine lines; spine: the title again.
  for (int i : {0, 1, 2}) {
    cv::Mat edge = tex(rects[static_cast<std::size_t>(i)]);
    for (int r = 0; r < edge.rows; r += 2)
      cv::line(edge, {0, r}, {edge.cols, r}, cv::Scalar(200 + rng.uniform(0, 30), 210, 215), 1);
  }
  cv::Mat spine = tex(rects[3]);
  spine.setTo(p.base);
  title(spine, design.brand + " - " + design.product, {spine.cols / 20, 0, spine.cols * 9 / 10, spine.rows}, p.ink,
        p.accent, design.font);
  std::array<cv::Rect2d, 6> rd;
  for (int i = 0; i < 6; ++i) rd[static_cast<std::size_t>(i)] = rects[static_cast<std::size_t>(i)];
  write_obj(dir, name, box_mesh(sx, sy, sz, rd, tex.size()), tex, 20, 0.15);
  return {name, "box", sx, sy, sz, mass, "+z", "target"};
}

/// Cylinder can: the label wraps around, front at -y; lids in the lower part of the texture.
CatalogEntry make_can(const std::filesystem::path& dir, const std::string& name, double diameter, double height,
                      double mass, const Design& design, const std::string& role) {
  cv::RNG rng(seed_of(name));
  const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
  const int C = px(kPi * diameter), H = px(height), D = px(diameter);
  cv::Mat tex(H + D, C, CV_8UC3, cv::Scalar(190, 190, 195));
  cv::Mat label = tex(cv::Rect(0, 0, C, H));
  // The label: front design in the middle half, panels on the back.
  draw_panel(label, design, rng);
  cv::Mat front = label(cv::Rect(C / 4, 0, C / 2, H));
  draw_front(front, design, rng);
  cv::rectangle(label, cv::Rect(0, 0, C, H / 16), cv::Scalar(170, 170, 175), -1);
  cv::rectangle(label, cv::Rect(0, H - H / 16, C, H / 16), cv::Scalar(170, 170, 175), -1);
  // Lids: metal rings and a ring pull.
  for (int k = 0; k < 2; ++k) {
    cv::Mat lid = tex(cv::Rect(k * D, H, D, D));
    for (int r = D / 2; r > 0; r -= std::max(2, D / 40))
      cv::circle(lid, {D / 2, D / 2}, r, cv::Scalar(150 + (r * 7) % 60, 150 + (r * 7) % 60, 160), 2, cv::LINE_AA);
    if (k == 0) {
      cv::ellipse(lid, {D / 2, D / 3}, {D / 6, D / 10}, 0, 0, 360, cv::Scalar(90, 90, 95), 3, cv::LINE_AA);
      cv::putText(lid, design.brand.substr(0, 3), {D / 3, D * 3 / 4}, cv::FONT_HERSHEY_SIMPLEX, D / 200.0,
                  cv::Scalar(60, 60, 60), 2, cv::LINE_AA);
    }
  }
  const double r = diameter / 2;
  const std::vector<cv::Vec2d> profile = {
      {r * 0.92, -height / 2}, {r, -height / 2 + 0.004}, {r, height / 2 - 0.004}, {r * 0.92, height / 2}};
  const double t_top = 0.0, t_bottom = static_cast<double>(H) / tex.rows;
  write_obj(dir, name,
            lathe_mesh(profile, 64, t_top, t_bottom, cv::Rect2d(0, H, D, D), cv::Rect2d(D, H, D, D), tex.size()), tex,
            60, 0.5);
  return {name, "cylinder", diameter, diameter, height, mass, "-y", role};
}

/// Bottle: body, shoulder, neck, cap; the label is on the body.
CatalogEntry make_bottle(const std::filesystem::path& dir, const std::string& name, double diameter, double height,
                         double mass, const Design& design) {
  cv::RNG rng(seed_of(name));
  const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
  const int C = px(kPi * diameter), H = px(height), D = px(diameter);
  cv::Mat tex(H + D, C, CV_8UC3, cv::Scalar(120, 160, 60));
  // Plastic colour with a vertical sheen, then the label over the body (z from 0.1 to 0.6 of height).
  for (int c = 0; c < C; ++c)
    cv::line(tex, {c, 0}, {c, H}, cv::Scalar(110 + 40 * std::sin(c * 0.02), 150 + 30 * std::sin(c * 0.02), 60), 1);
  const int label_top = H * 4 / 10, label_bottom = H * 9 / 10;
  cv::Mat label = tex(cv::Rect(0, label_top, C, label_bottom - label_top));
  draw_panel(label, design, rng);
  cv::Mat front = label(cv::Rect(C / 4, 0, C / 2, label.rows));
  draw_front(front, design, rng);
  cv::rectangle(tex, cv::Rect(0, 0, C, H / 20), cv::Scalar(30, 30, 200), -1);  // the cap
  for (int x = 0; x < C; x += 8) cv::line(tex, {x, 0}, {x, H / 20}, cv::Scalar(20, 20, 150), 2);
  cv::Mat cap = tex(cv::Rect(0, H, D, D));
  cap.setTo(cv::Scalar(30, 30, 200));
  cv::putText(cap, design.brand.substr(0, 4), {D / 5, D / 2}, cv::FONT_HERSHEY_SIMPLEX, D / 300.0,
              cv::Scalar(240, 240, 240), 2, cv::LINE_AA);
  const double r = diameter / 2;
  const double h = height;
  std::vector<cv::Vec2d> profile;
  profile.push_back({r * 0.9, -h / 2});
  profile.push_back({r, -h / 2 + 0.005});
  profile.push_back({r, h * 0.15});
  for (int i = 1; i <= 8; ++i) {  // shoulder: cosine blend to the neck
    const double s = i / 8.0;
    profile.push_back({0.4 * r + 0.6 * r * 0.5 * (1 + std::cos(kPi * s)), h * 0.15 + s * h * 0.2});
  }
  profile.push_back({0.4 * r, h * 0.40});
  profile.push_back({0.44 * r, h * 0.40});
  profile.push_back({0.44 * r, h / 2});
  write_obj(dir, name,
            lathe_mesh(profile, 64, 0.0, static_cast<double>(H) / tex.rows, cv::Rect2d(0, H, D, D),
                       cv::Rect2d(D, H, D, D), tex.size()),
            tex, 80, 0.6);
  return {name, "bottle", diameter, diameter, height, mass, "-y", "target"};
}

// --- Prints for the perception evaluation (eval part "objects"): textures that differ in how
// much they give SIFT. Each is the front (-y, up when the box lies at rpy -90) of a plain box.

/// Photo-like: coloured 1/f noise (the amplitude spectrum of natural images), contrast-stretched.
cv::Mat photo_print(int W, int H, cv::RNG& rng) {
  const int N = cv::getOptimalDFTSize(std::max(W, H));
  std::vector<cv::Mat> channels;
  for (int c = 0; c < 3; ++c) {
    cv::Mat spectrum(N, N, CV_32FC2);
    for (int y = 0; y < N; ++y)
      for (int x = 0; x < N; ++x) {
        const double fy = std::min(y, N - y), fx = std::min(x, N - x);
        const double f = std::sqrt(fx * fx + fy * fy);
        const double amplitude = f > 0 ? 1.0 / f : 0.0;
        const double phase = rng.uniform(0.0, 2 * kPi);
        spectrum.at<cv::Vec2f>(y, x) = {static_cast<float>(amplitude * std::cos(phase)),
                                        static_cast<float>(amplitude * std::sin(phase))};
      }
    cv::Mat field;
    cv::dft(spectrum, field, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT);
    cv::Mat crop = field(cv::Rect(0, 0, W, H)).clone();
    cv::normalize(crop, crop, 0, 255, cv::NORM_MINMAX);
    crop.convertTo(crop, CV_8U);
    channels.push_back(crop);
  }
  // Mix the channels so the colours are correlated, as in photographs.
  cv::Mat out;
  cv::merge(std::vector<cv::Mat>{channels[0], (channels[0] + channels[1]) / 2, (channels[0] + channels[2]) / 2}, out);
  return out;
}

/// Sparse: a plain colour with a few large shapes and a small logo.
cv::Mat sparse_print(int W, int H, cv::RNG& rng, const Palette& p) {
  cv::Mat face(H, W, CV_8UC3, p.base);
  for (int k = 0; k < 4; ++k) {
    const cv::Point c(rng.uniform(W / 6, W * 5 / 6), rng.uniform(H / 6, H * 5 / 6));
    const int r = rng.uniform(std::min(W, H) / 12, std::min(W, H) / 6);
    if (k % 2 == 0)
      cv::circle(face, c, r, jitter(rng, p.accent, 30), -1, cv::LINE_AA);
    else
      cv::rectangle(face, cv::Rect(c.x - r, c.y - r / 2, 2 * r, r), jitter(rng, p.second, 30), -1, cv::LINE_AA);
  }
  logo(face, {W * 4 / 5, H * 4 / 5}, std::min(W, H) / 12, p, "SP");
  return face;
}

/// Repetitive: one small tile (shapes and a word) printed 4 x 3 times.
cv::Mat tiled_print(int W, int H, cv::RNG& rng, const Palette& p) {
  const int tw = W / 4, th = H / 3;
  cv::Mat tile(th, tw, CV_8UC3, p.base);
  scatter_shapes(tile, rng, p, 10);
  cv::putText(tile, "TILE", {tw / 8, th * 2 / 3}, cv::FONT_HERSHEY_SIMPLEX, tw / 160.0, p.ink, 2, cv::LINE_AA);
  cv::Mat face(H, W, CV_8UC3, p.base);
  for (int y = 0; y + th <= H; y += th)
    for (int x = 0; x + tw <= W; x += tw) tile.copyTo(face(cv::Rect(x, y, tw, th)));
  return face;
}

/// One word on a plain colour.
cv::Mat word_print(int W, int H, const Palette& p, const std::string& word) {
  cv::Mat face(H, W, CV_8UC3, p.base);
  int baseline = 0;
  const double scale = W / 260.0;
  const cv::Size size = cv::getTextSize(word, cv::FONT_HERSHEY_DUPLEX, scale, 3, &baseline);
  cv::putText(face, word, {(W - size.width) / 2, (H + size.height) / 2}, cv::FONT_HERSHEY_DUPLEX, scale, p.ink, 3,
              cv::LINE_AA);
  return face;
}

/// A word and a small label (a sticker with a line of print and a bar code) on a plain colour: a
/// plain box with little on it, the features clustered in two places.
cv::Mat word_and_label_print(int W, int H, const Palette& p) {
  cv::Mat face(H, W, CV_8UC3, p.base);
  int baseline = 0;
  const double scale = W / 320.0;
  const cv::Size size = cv::getTextSize("NORD", cv::FONT_HERSHEY_TRIPLEX, scale, 3, &baseline);
  cv::putText(face, "NORD", {W / 10, H / 3 + size.height / 2}, cv::FONT_HERSHEY_TRIPLEX, scale, p.accent, 3,
              cv::LINE_AA);
  const cv::Rect label(W * 3 / 5, H * 3 / 5, W / 4, H / 4);
  cv::rectangle(face, label, cv::Scalar(245, 245, 245), -1, cv::LINE_AA);
  cv::putText(face, "250 g", {label.x + label.width / 10, label.y + label.height / 3}, cv::FONT_HERSHEY_SIMPLEX,
              label.width / 260.0, p.ink, 1, cv::LINE_AA);
  // A bar code: bars of 1 to 3 units, from a fixed pattern.
  const int unit = std::max(1, label.width / 60);
  int x = label.x + label.width / 10;
  const int widths[] = {1, 2, 1, 3, 1, 1, 2, 3, 1, 2, 2, 1, 3, 1, 2, 1, 1, 3};
  for (std::size_t k = 0; k < std::size(widths) && x < label.x + label.width * 9 / 10; ++k) {
    if (k % 2 == 0)
      cv::rectangle(face, cv::Rect(x, label.y + label.height / 2, widths[k] * unit, label.height * 2 / 5), p.ink, -1);
    x += widths[k] * unit;
  }
  return face;
}

CatalogEntry make_print_box(const std::filesystem::path& dir, const std::string& name, double sx, double sy, double sz,
                            double mass, const cv::Mat& print, const Palette& p) {
  const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
  const int X = px(sx), Y = px(sy), Z = px(sz);
  cv::Mat tex(2 * Y + Z, 2 * (X + Y), CV_8UC3, p.second);
  const std::array<cv::Rect, 6> rects = {
      {{0, Y, X, Z}, {X, Y, Y, Z}, {X + Y, Y, X, Z}, {2 * X + Y, Y, Y, Z}, {0, 0, X, Y}, {0, Y + Z, X, Y}}};
  cv::Mat front = tex(rects[0]);
  cv::resize(print, front, front.size(), 0, 0, cv::INTER_AREA);
  std::array<cv::Rect2d, 6> rd;
  for (int i = 0; i < 6; ++i) rd[static_cast<std::size_t>(i)] = rects[static_cast<std::size_t>(i)];
  write_obj(dir, name, box_mesh(sx, sy, sz, rd, tex.size()), tex, 30, 0.25);
  return {name, "box", sx, sy, sz, mass, "-y", "print"};
}

CatalogEntry make_table(const std::filesystem::path& dir, double sx, double sy, double sz) {
  cv::RNG rng(seed_of("table"));
  cv::Mat tex = wood(1600, 1000, rng);
  // Printed placemat-like marks help nothing grasp-wise but make the background realistic.
  const cv::Rect2d all(0, 0, tex.cols, tex.rows);
  const cv::Rect2d strip(0, 0, tex.cols, 20);
  write_obj(dir, "table", box_mesh(sx, sy, sz, {strip, strip, strip, strip, all, strip}, tex.size()), tex, 10, 0.1);
  return {"table", "box", sx, sy, sz, 0.0, "+z", "table"};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: siftservo_make_assets OUTPUT_DIR\n";
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  cv::setNumThreads(1);  // identical output whatever the machine
  const Design cereal{"CORNY", "Golden Flakes", {{40, 170, 240}, {20, 90, 200}, {240, 240, 250}, {40, 30, 120}}};
  const Design tea{"LEAFTEA",
                   "Earl Grey 20 bags",
                   {{90, 140, 40}, {40, 80, 20}, {200, 230, 240}, {20, 30, 20}},
                   cv::FONT_HERSHEY_TRIPLEX};
  const Design soup{"SOUPCO", "Tomato Soup", {{40, 40, 200}, {230, 230, 240}, {40, 200, 240}, {20, 20, 60}}};
  const Design book{"THE ROBOT",
                    "A Novel of Hands",
                    {{120, 60, 30}, {200, 150, 60}, {60, 200, 240}, {250, 250, 250}},
                    cv::FONT_HERSHEY_COMPLEX};
  const Design water{"AQUALIA", "Mineral Water", {{230, 180, 90}, {250, 240, 220}, {40, 40, 220}, {90, 40, 10}}};
  const Design crackers{"CRACKLE",
                        "Sea Salt Crackers",
                        {{60, 200, 220}, {30, 120, 200}, {250, 250, 250}, {20, 40, 90}},
                        cv::FONT_HERSHEY_TRIPLEX};
  // Distractors: the look of their targets (palette, layout, font), other names.
  const Design cereal_like{"CORNO", "Honey Flakes", {{50, 160, 235}, {30, 100, 205}, {235, 240, 250}, {50, 30, 110}}};
  const Design soup_like{"SOUPY", "Tomato Cream", {{50, 40, 190}, {225, 225, 235}, {50, 190, 235}, {25, 20, 70}}};

  std::vector<CatalogEntry> catalog;
  catalog.push_back(make_box(dir, "cereal_box", 0.19, 0.07, 0.27, 0.40, cereal, "target"));
  catalog.push_back(make_box(dir, "tea_box", 0.15, 0.065, 0.075, 0.12, tea, "target"));
  catalog.push_back(make_can(dir, "soup_can", 0.066, 0.115, 0.40, soup, "target"));
  catalog.push_back(make_book(dir, "book", 0.15, 0.22, 0.03, 0.45, book));
  catalog.push_back(make_bottle(dir, "water_bottle", 0.07, 0.20, 0.55, water));
  catalog.push_back(make_box(dir, "cracker_box", 0.16, 0.06, 0.21, 0.25, crackers, "target"));
  catalog.push_back(make_box(dir, "distractor_cereal_box", 0.18, 0.065, 0.25, 0.38, cereal_like, "distractor"));
  catalog.push_back(make_can(dir, "distractor_soup_can", 0.066, 0.115, 0.40, soup_like, "distractor"));
  catalog.push_back(make_table(dir, 1.2, 0.8, 0.03));
  // Prints for the perception evaluation: 15 x 7 x 7.5 cm boxes like the tea box.
  const Palette print_palette{{70, 120, 200}, {180, 190, 200}, {40, 200, 240}, {30, 30, 40}};
  {
    const auto px = [](double m) { return static_cast<int>(std::lround(m * kPixelsPerMetre)); };
    const int W = px(0.15), H = px(0.075);
    cv::RNG rng(seed_of("prints"));
    catalog.push_back(
        make_print_box(dir, "photo_box", 0.15, 0.065, 0.075, 0.12, photo_print(W, H, rng), print_palette));
    catalog.push_back(make_print_box(dir, "sparse_box", 0.15, 0.065, 0.075, 0.12,
                                     sparse_print(W, H, rng, print_palette), print_palette));
    catalog.push_back(make_print_box(dir, "tiled_box", 0.15, 0.065, 0.075, 0.12, tiled_print(W, H, rng, print_palette),
                                     print_palette));
    catalog.push_back(make_print_box(
        dir, "word_box", 0.15, 0.065, 0.075, 0.12,
        word_print(W, H, {{220, 225, 230}, {180, 190, 200}, {40, 40, 200}, {20, 20, 150}}, "ZEN"), print_palette));
    catalog.push_back(make_print_box(
        dir, "label_box", 0.15, 0.065, 0.075, 0.12,
        word_and_label_print(W, H, {{200, 215, 225}, {170, 180, 190}, {30, 90, 30}, {25, 25, 25}}), print_palette));
  }

  std::ofstream out(dir / "catalog.txt");
  out << "# name kind size_x size_y size_z mass_kg view role (metres, model origin at the box centre)\n";
  for (const CatalogEntry& e : catalog)
    out << e.name << ' ' << e.kind << ' ' << e.sx << ' ' << e.sy << ' ' << e.sz << ' ' << e.mass << ' ' << e.view << ' '
        << e.role << '\n';
  return 0;
}
