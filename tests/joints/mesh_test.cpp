// Tests of the STL and OBJ readers: valid files of each kind, and malformed, missing or truncated files
// giving a MeshError that names the file. A small deterministic fuzz loop checks that garbage never crashes
// the readers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "dlsm/joints/joints.hpp"

namespace dlsm::joints {
namespace {

namespace fs = std::filesystem;

class MeshFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("dlsm_mesh_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& content) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << content;
    return path;
  }
  // Expects read_mesh(path) to throw a MeshError whose message contains the path and every fragment.
  static void expect_error(const std::string& path, std::initializer_list<const char*> fragments) {
    try {
      read_mesh(path);
      ADD_FAILURE() << "no MeshError for " << path;
    } catch (const MeshError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      for (const char* f : fragments)
        EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
    }
  }
  fs::path dir_;
};

const char* kAsciiSquare =
    "solid square\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 0 0\n"
    "      vertex 1 1 0\n"
    "    endloop\n"
    "  endfacet\n"
    "  facet normal 0 0 1\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 1 0\n"
    "      vertex 0 1 0\n"
    "    endloop\n"
    "  endfacet\n"
    "endsolid square\n";

void put_u32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xffu);
}
void put_f32(std::string& s, float f) {
  std::uint32_t v = 0;
  std::memcpy(&v, &f, 4);
  put_u32(s, v);
}
std::string binary_stl(const std::vector<std::array<float, 9>>& tris, const std::string& header = "binary") {
  std::string s = header;
  s.resize(80, ' ');
  put_u32(s, static_cast<std::uint32_t>(tris.size()));
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) put_f32(s, 0.0f);  // normal, ignored
    for (const float f : t) put_f32(s, f);
    s += std::string(2, '\0');  // attribute byte count
  }
  return s;
}

TEST_F(MeshFiles, AsciiStl) {
  const MeshReadResult r = read_mesh(write("square.stl", kAsciiSquare));
  ASSERT_EQ(r.triangles.size(), 2u);
  EXPECT_EQ(r.degenerate_dropped, 0u);
  EXPECT_EQ(r.triangles[0].b, Vec3(1, 0, 0));
  EXPECT_EQ(r.triangles[1].c, Vec3(0, 1, 0));
  EXPECT_NEAR(total_area(r.triangles), 1.0, 1e-12);
  // Upper-case extension and keywords, CRLF line ends, exponents, '+' signs, two solids, a degenerate facet.
  std::string crlf =
      "SOLID a\r\nFACET NORMAL 0 0 0\r\nOUTER LOOP\r\nVERTEX 0 0 1e0\r\nVERTEX +2.5 0 1\r\nVERTEX 0 2.5E0 "
      "1\r\n"
      "ENDLOOP\r\nENDFACET\r\nENDSOLID a\r\n"
      "solid b\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 2 0 0 endloop endfacet "
      "endsolid\n";
  const MeshReadResult c = read_mesh(write("upper.STL", crlf));
  ASSERT_EQ(c.triangles.size(), 1u);
  EXPECT_EQ(c.degenerate_dropped, 1u);
  EXPECT_EQ(c.triangles[0].b, Vec3(2.5, 0, 1));
}

TEST_F(MeshFiles, BinaryStl) {
  const std::vector<std::array<float, 9>> tris{{0, 0, 0, 1, 0, 0, 0, 1, 0},
                                               {0, 0, 0, 1, 0, 0, 2, 0, 0},  // degenerate
                                               {0.5f, 0.25f, -1, 3, 0.25f, -1, 0.5f, 4, 2}};
  // A binary header starting with "solid" must not fool the detection.
  for (const char* header : {"binary header", "solid but binary"}) {
    const MeshReadResult r = read_mesh(write("b.stl", binary_stl(tris, header)));
    ASSERT_EQ(r.triangles.size(), 2u) << header;
    EXPECT_EQ(r.degenerate_dropped, 1u);
    EXPECT_EQ(r.triangles[1].a, Vec3(0.5, 0.25, -1));
    EXPECT_EQ(r.triangles[1].c, Vec3(0.5, 4, 2));
    EXPECT_TRUE(r.warnings.empty());
  }
  EXPECT_TRUE(read_mesh(write("empty.stl", binary_stl({}))).triangles.empty());
  // Trailing bytes are ignored with a warning.
  const MeshReadResult t = read_mesh(write("trail.stl", binary_stl(tris) + "xyz"));
  EXPECT_EQ(t.triangles.size(), 2u);
  EXPECT_EQ(t.warnings.size(), 1u);
}

TEST_F(MeshFiles, BinaryStlErrors) {
  const std::vector<std::array<float, 9>> tris{{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 1, 0, 0, 0, 1, 1}};
  const std::string good = binary_stl(tris);
  expect_error(write("trunc.stl", good.substr(0, good.size() - 10)), {"truncated binary STL", "triangle 1"});
  expect_error(write("short.stl", good.substr(0, 50)), {"truncated binary STL", "84"});
  // A huge declared count in a small file must fail, not allocate.
  std::string huge = good;
  huge[80] = huge[81] = huge[82] = huge[83] = '\xff';
  expect_error(write("huge.stl", huge), {"truncated", "4294967295"});
  std::string nan = binary_stl({{0, 0, 0, 1, 0, 0, 0, std::nanf(""), 0}});
  expect_error(write("nan.stl", nan), {"byte offset 124", "finite"});  // 84 + 12 + 4 * 7
  expect_error(write("empty.stl", ""), {"truncated"});
}

TEST_F(MeshFiles, AsciiStlErrors) {
  std::string s = kAsciiSquare;
  s.erase(s.find("    endloop\n"), 12);  // first facet loses its endloop (line 7)
  expect_error(write("noendloop.stl", s), {"line 7", "expected 'endloop'", "'endfacet'"});
  s = kAsciiSquare;
  s.replace(s.find("vertex 1 0 0"), 12, "vertex 1 x 0");
  expect_error(write("nonnum.stl", s), {"line 5", "finite number", "'x'"});
  s = kAsciiSquare;
  s.replace(s.find("vertex 1 0 0"), 12, "vertex 1 nan 0");
  expect_error(write("nan.stl", s), {"line 5", "finite number"});
  s = kAsciiSquare;
  s.replace(s.find("vertex 1 0 0"), 12, "vertex 1 1e999 0");
  expect_error(write("inf.stl", s), {"line 5", "finite number"});
  s = kAsciiSquare;
  expect_error(write("cut.stl", s.substr(0, s.find("endsolid"))), {"end of file", "'endsolid'"});
  expect_error(write("words.stl", "solid x\nhello\n"), {"line 2", "'hello'"});
  expect_error(write("solid.stl", "solid"), {"end of file"});
  // Text start but a control byte, and not a binary STL either.
  expect_error(write("ctl.stl", "solid x\n\x01 facet"), {"byte offset 8", "neither ASCII STL", "nor binary"});
}

TEST_F(MeshFiles, Obj) {
  const std::string obj =
      "# a quad and a triangle\n"
      "mtllib x.mtl\n"
      "o thing\n"
      "v 0 0 0\n"
      "v 2 0 0\n"
      "v 2 2 0   # trailing comment\n"
      "v 0 2 0 1.0\n"
      "vt 0 0\n"
      "vn 0 0 1\n"
      "g quad\n"
      "usemtl rock\n"
      "s off\n"
      "f 1/1/1 2/1/1 3//1 4\n"
      "v 5 5 5\n"
      "v 6 5 5\n"
      "v 5 6 5\n"
      "f -3 -2 -1\n"
      "f 1 2 2\n";  // degenerate
  const MeshReadResult r = read_mesh(write("m.OBJ", obj));
  ASSERT_EQ(r.triangles.size(), 3u);
  EXPECT_EQ(r.degenerate_dropped, 1u);
  EXPECT_NEAR(total_area(r.triangles), 4.5, 1e-12);
  EXPECT_EQ(r.triangles[1].a, Vec3(0, 0, 0));  // fan from the first vertex
  EXPECT_EQ(r.triangles[1].c, Vec3(0, 2, 0));
  EXPECT_EQ(r.triangles[2].a, Vec3(5, 5, 5));
  EXPECT_EQ(r.triangles[2].c, Vec3(5, 6, 5));
}

TEST_F(MeshFiles, ObjErrors) {
  const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_error(write("range.obj", v + "f 1 2 4\n"), {"line 4", "index 4 out of range", "3 vertices"});
  expect_error(write("neg.obj", v + "f -1 -2 -4\n"), {"line 4", "index -4 out of range"});
  expect_error(write("zero.obj", v + "f 0 1 2\n"), {"line 4", "index 0"});
  expect_error(write("two.obj", v + "f 1 2\n"), {"line 4", "at least 3 vertices"});
  expect_error(write("bad.obj", v + "f 1 a 2\n"), {"line 4", "vertex index", "'a'"});
  expect_error(write("coord.obj", "v 0 0\n"), {"line 1", "3 coordinates"});
  expect_error(write("nan.obj", "v 0 nan 0\n"), {"line 1", "finite"});
  expect_error(write("unknown.obj", v + "\nbogus 1 2\n"), {"line 5", "'bogus'"});
  expect_error(write("overflow.obj", v + "f 1 2 99999999999999999999999\n"), {"line 4", "vertex index"});
}

TEST_F(MeshFiles, MissingFileAndUnknownExtension) {
  const std::string missing = (dir_ / "nope.stl").string();
  expect_error(missing, {"does not exist"});
  expect_error((dir_ / "nope.obj").string(), {"does not exist"});
  expect_error(write("mesh.ply", "ply\n"), {"unknown extension", ".ply"});
  expect_error(dir_.string() + "/", {});  // a directory
  fs::create_directories(dir_ / "d.stl");
  expect_error((dir_ / "d.stl").string(), {"not a regular file"});
}

// Garbage and mutated valid files: either a result or a MeshError, never a crash, a hang or another
// exception.
TEST_F(MeshFiles, FuzzLite) {
  std::mt19937 rng(7);
  const std::string ascii = kAsciiSquare;
  const std::string binary = binary_stl({{0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 0, 1, 0, 0, 0, 1, 1}});
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\nf -1 -2 -3 1\n";
  std::uniform_int_distribution<int> byte(0, 255);
  int parsed = 0, errors = 0;
  for (int iter = 0; iter < 300; ++iter) {
    const int kind = iter % 4;
    std::string s = kind == 0 ? ascii : kind == 1 ? binary : kind == 2 ? obj : std::string(rng() % 200, 'x');
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < edits && !s.empty(); ++k) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 3) {
        case 0:
          s[at] = static_cast<char>(byte(rng));
          break;
        case 1:
          s.erase(at, 1 + rng() % 16);
          break;
        default:
          s.insert(at, 1, static_cast<char>(byte(rng)));
          break;
      }
    }
    const std::string path = write(kind == 2 ? "f.obj" : "f.stl", s);
    try {
      read_mesh(path);
      ++parsed;
    } catch (const MeshError&) {
      ++errors;
    }
  }
  EXPECT_EQ(parsed + errors, 300);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace dlsm::joints
