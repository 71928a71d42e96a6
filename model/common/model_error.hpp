// The one exception type of the model path: bad checkpoints, tokenizer files and requests.
// Its message always names the file (and tensor or field) at fault.
#pragma once

#include <stdexcept>
#include <string>

namespace cadmate::model {

class ModelError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace cadmate::model
