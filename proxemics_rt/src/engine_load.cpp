// The engine's loader and quantiser for the default network (non-RT; run before the loop).
#include "engine_load.hpp"

namespace proxbase::proxemics {

template bool DefaultEngine::load(const ModelData& model, std::string* error);
template void DefaultEngine::quantize_weights();

}  // namespace proxbase::proxemics
