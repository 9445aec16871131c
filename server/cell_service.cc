#include "server/cell_service.h"

#include <algorithm>
#include <string>

#include "absl/strings/str_cat.h"
#include "server/convert/convert.h"
#include "server/status.h"
#include "server/unary_call.h"

namespace cellpath::server {
namespace {

v1::CellLoadState ToProto(CellListing::State state) {
  switch (state) {
    case CellListing::State::kNotLoaded:
      return v1::CELL_LOAD_STATE_NOT_LOADED;
    case CellListing::State::kLoading:
      return v1::CELL_LOAD_STATE_LOADING;
    case CellListing::State::kLoaded:
      return v1::CELL_LOAD_STATE_LOADED;
    case CellListing::State::kFailed:
      return v1::CELL_LOAD_STATE_FAILED;
  }
  return v1::CELL_LOAD_STATE_UNSPECIFIED;
}

}  // namespace

grpc::ServerUnaryReactor* CellServiceImpl::ListCells(grpc::CallbackServerContext* context,
                                                     const v1::ListCellsRequest* request,
                                                     v1::ListCellsResponse* response) {
  CellCache* cells = env_->cells;
  return UnaryCall::Start(
      env_, context, "ListCells", std::nullopt,
      [cells, request, response](const std::shared_ptr<const core::PreparedCell>&,
                                 const core::Interrupt& interrupt, RequestLog*) {
        if (request->page_size() < 0) {
          return ToGrpcStatus(absl::InvalidArgumentError(
              absl::StrCat("page_size must be >= 0, got ", request->page_size())));
        }
        const int page_size =
            request->page_size() == 0 ? 100 : std::min(request->page_size(), 1000);
        // Headers only (cell.yaml and the URDF's robot name): no cell is loaded, and the
        // call's deadline is checked between cells.
        absl::StatusOr<std::vector<CellListing>> listed = cells->List(&interrupt);
        if (!listed.ok()) return ToGrpcStatus(listed.status());
        const std::vector<CellListing>& listings = *listed;
        auto it = request->page_token().empty()
                      ? listings.begin()
                      : std::upper_bound(listings.begin(), listings.end(), request->page_token(),
                                         [](const std::string& token, const CellListing& l) {
                                           return token < l.id;
                                         });
        for (; it != listings.end() && response->cells_size() < page_size; ++it) {
          v1::CellSummary* summary = response->add_cells();
          summary->set_cell_id(it->id);
          summary->set_name(it->name);
          summary->set_description(it->description);
          summary->set_robot_name(it->robot_name);
          summary->set_load_state(ToProto(it->state));
          if (!it->error.ok()) summary->set_load_error(ToGrpcStatus(it->error).error_message());
        }
        if (it != listings.end())
          response->set_next_page_token(response->cells().rbegin()->cell_id());
        return grpc::Status::OK;
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::GetCell(grpc::CallbackServerContext* context,
                                                   const v1::GetCellRequest* request,
                                                   v1::GetCellResponse* response) {
  return UnaryCall::Start(env_, context, "GetCell", request->cell_id(),
                          [request, response](const std::shared_ptr<const core::PreparedCell>& cell,
                                              const core::Interrupt&, RequestLog*) {
                            convert::ToProto(*cell, request->cell_id(), response->mutable_cell());
                            return grpc::Status::OK;
                          });
}

}  // namespace cellpath::server
