#include "adp/blob_layout.hpp"
#include "adp/fault.hpp"

namespace adp {

namespace blob {

const char* status_name(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::TooShort: return "too short";
    case Status::BadMagic: return "bad magic";
    case Status::BadVersion: return "unsupported version";
    case Status::BadHeaderSize: return "bad header size";
    case Status::BadLength: return "length does not match header";
    case Status::ShapeMismatch: return "network shapes do not match the firmware";
    case Status::BadCrc: return "CRC mismatch";
    case Status::NonFinite: return "non-finite number";
    case Status::BadRange: return "inconsistent limits, envelope or scaling";
    case Status::NotMonotone: return "dead-zone inverse table not monotone";
    case Status::NotLoaded: return "no parameters loaded";
    case Status::NotQuantisable: return "networks not representable in fixed point";
  }
  return "unknown";
}

}  // namespace blob

const char* fault_name(FaultCode c) noexcept {
  switch (c) {
    case FaultCode::None: return "none";
    case FaultCode::BadParams: return "bad parameters";
    case FaultCode::NonFiniteState: return "non-finite state";
    case FaultCode::OutOfEnvelope: return "state outside envelope";
    case FaultCode::SensorSpike: return "sensor spike";
    case FaultCode::StuckSensor: return "stuck sensor";
    case FaultCode::ModelResidual: return "model residual";
    case FaultCode::DeadlineMiss: return "deadline miss";
    case FaultCode::AdaptationLimit: return "dead-zone estimate at the edge of its range";
  }
  return "unknown";
}

}  // namespace adp
