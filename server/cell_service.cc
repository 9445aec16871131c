#include "server/cell_service.h"

#include <algorithm>
#include <string>

#include "absl/strings/str_cat.h"
#include "server/convert/convert.h"
#include "server/request_log.h"
#include "server/status.h"

namespace cellpath::server {

grpc::Status CellServiceImpl::ListCells(grpc::ServerContext* context,
                                        const v1::ListCellsRequest* request,
                                        v1::ListCellsResponse* response) {
  RequestLog log("ListCells");
  if (auto s = Authorize(*context, *authenticator_); !s.ok()) return log.Finish(ToGrpcStatus(s));
  return log.Finish(GuardHandler("ListCells", [&] {
    if (request->page_size() < 0) {
      return ToGrpcStatus(absl::InvalidArgumentError(
          absl::StrCat("page_size must be >= 0, got ", request->page_size())));
    }
    const int page_size = request->page_size() == 0 ? 100 : std::min(request->page_size(), 1000);
    const std::vector<std::string> ids = cells_->ListIds();
    auto it = std::upper_bound(ids.begin(), ids.end(), request->page_token());
    if (request->page_token().empty()) it = ids.begin();
    for (; it != ids.end() && response->cells_size() < page_size; ++it) {
      v1::CellSummary* summary = response->add_cells();
      summary->set_cell_id(*it);
      absl::StatusOr<std::shared_ptr<const core::PreparedCell>> cell = cells_->Get(*it);
      if (!cell.ok()) {
        summary->set_load_error(ToGrpcStatus(cell.status()).error_message());
        continue;
      }
      summary->set_name((*cell)->cell().name);
      summary->set_description((*cell)->cell().description);
      summary->set_robot_name((*cell)->cell().robot.name());
    }
    if (it != ids.end()) response->set_next_page_token(response->cells().rbegin()->cell_id());
    return grpc::Status::OK;
  }));
}

grpc::Status CellServiceImpl::GetCell(grpc::ServerContext* context,
                                      const v1::GetCellRequest* request,
                                      v1::GetCellResponse* response) {
  RequestLog log("GetCell");
  log.set_cell(request->cell_id());
  if (auto s = Authorize(*context, *authenticator_); !s.ok()) return log.Finish(ToGrpcStatus(s));
  return log.Finish(GuardHandler("GetCell", [&] {
    absl::StatusOr<std::shared_ptr<const core::PreparedCell>> cell =
        cells_->Get(request->cell_id());
    if (!cell.ok()) return ToGrpcStatus(cell.status());
    convert::ToProto(**cell, request->cell_id(), response->mutable_cell());
    return grpc::Status::OK;
  }));
}

}  // namespace cellpath::server
