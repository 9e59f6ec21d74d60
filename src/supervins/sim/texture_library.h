#pragma once
// The textures a scene is painted with: real photographs from Debian's image packages
// (plasma-workspace-wallpapers' photographic wallpapers, gimp-data's tileable material
// patterns), or procedural textures when none are installed (or when asked for, e.g. in tests
// that must not depend on the machine).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "supervins/sim/mipmapped_texture.h"

namespace supervins::sim {

enum class TextureSource {
  kAuto,        ///< photographs when found, procedural otherwise
  kPhotos,      ///< photographs; an error when none are found
  kProcedural,  ///< procedural only
};

struct TextureConfig {
  TextureSource source = TextureSource::kAuto;
  std::filesystem::path wallpaper_folder = "/usr/share/wallpapers";
  /// The photographic wallpapers with texture everywhere (the other Plasma wallpapers are
  /// vector art with large flat areas, which would leave textureless walls).
  std::vector<std::string> wallpapers = {"BytheWater", "ColorfulCups", "EveningGlow", "FallenLeaf",
                                         "Grey",       "OneStandsOut", "Path",        "Autumn"};
  std::filesystem::path pattern_folder = "/usr/share/gimp/2.0/patterns";
  /// gimp-data pattern categories that are photographs of materials (Legacy, Sky, Water and
  /// Food are synthetic or unsuitable as surfaces).
  std::vector<std::string> pattern_categories = {"Stone", "Wood", "Paper", "Fabric", "Animal", "Plant"};
  int photo_size = 1024;      ///< side of a photo texture (power of two)
  int pattern_size = 256;     ///< side of a pattern texture (power of two)
  int procedural_size = 512;  ///< side of a procedural texture (power of two)
  int procedural_count = 10;  ///< how many procedural textures (fallback)
  /// Reflectance range that the 1st..99th percentile of each image is stretched to: photos
  /// differ widely in exposure, and the sensor model wants comparable surfaces.
  float reflectance_min = 0.06f;
  float reflectance_max = 0.90f;
};

enum class TextureKind {
  kPhoto,    ///< a large photograph: walls, floors, big objects
  kPattern,  ///< a small tileable material: furniture
  kProcedural,
  kPaint,  ///< a painted surface: near-uniform reflectance (scene.materials.plain_share)
};

class TextureLibrary {
 public:
  /// Loads what `config` asks for. Throws ConfigError for kPhotos when no photograph is found.
  static TextureLibrary load(const TextureConfig& config, std::uint64_t seed);
  /// Procedural textures only, `count` of side `size`.
  static TextureLibrary procedural(int count, int size, std::uint64_t seed, const TextureConfig& config = {});

  /// Adds a texture (CV_32FC1, square power of two); returns its index.
  std::size_t add(const cv::Mat& image, std::string name, TextureKind kind);

  std::size_t size() const { return textures_.size(); }
  const MipmappedTexture& texture(std::size_t i) const { return textures_[i]; }
  const std::string& name(std::size_t i) const { return names_[i]; }
  TextureKind kind(std::size_t i) const { return kinds_[i]; }
  /// Indices of the textures of one kind (photos and procedural count as "large"; paint is
  /// neither, it is only used where the materials ask for plain surfaces).
  std::vector<std::size_t> largeTextures() const;
  std::vector<std::size_t> smallTextures() const;
  std::vector<std::size_t> paintTextures() const;

 private:
  std::vector<MipmappedTexture> textures_;
  std::vector<std::string> names_;
  std::vector<TextureKind> kinds_;
};

/// Reads a GIMP pattern file (.pat: big-endian header, then 8-bit grey/RGB(A) pixels) as grey.
/// Throws InputError naming the file when it is malformed.
cv::Mat readGimpPattern(const std::filesystem::path& path);

/// A procedural texture: multi-octave value noise under random anti-aliased rectangles, discs
/// and strokes (corners and edges at every scale), reflectances in [0, 1].
cv::Mat makeProceduralTexture(int size, std::uint64_t seed, std::uint64_t index);

/// A painted surface: reflectance `level` with a little low-frequency unevenness and fine grain,
/// of relative std `noise` in all (0.015: 1.5 DN at 100 DN, below the sensor's own noise).
cv::Mat makePaintTexture(int size, std::uint64_t seed, std::uint64_t index, double level, double noise);

}  // namespace supervins::sim
